#!/usr/bin/python3
"""Free energy against time of PFHub benchmark 1 runs against a reference, and their relative error.

Usage: tools/plot_pfhub.py REFERENCE.txt OUT.png LABEL=MONITOR.csv [LABEL=MONITOR.csv ...]

REFERENCE.txt: docs/data/pfhub1{a,d}_reference.txt (first numeric block: time, energy). Each
MONITOR.csv is a spamguv -mon_file; the error panel uses the rows at the reference's times.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pfhub_compare import read_reference  # noqa: E402


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    ref = read_reference(sys.argv[1])
    fig, (ax, ex) = plt.subplots(1, 2, figsize=(11, 4.2))
    ts = sorted(t for t in ref if t > 0)
    ax.loglog(ts, [ref[t] for t in ts], "k-", lw=2.5, alpha=0.35, label="reference")
    for item in sys.argv[3:]:
        label, path = item.rsplit("=", 1)
        rows = list(csv.DictReader(open(path)))
        t = [float(r["time"]) for r in rows if float(r["time"]) > 0]
        e = [float(r["energy"]) for r in rows if float(r["time"]) > 0]
        ax.loglog(t, e, lw=1.2, label=label)
        at = {float(r["time"]): float(r["energy"]) for r in rows}
        common = [x for x in ts if x in at]
        ex.semilogx(common, [100 * (at[x] - ref[x]) / ref[x] for x in common], "o-", ms=3, label=label)
    ax.set_xlabel("t")
    ax.set_ylabel("F")
    ax.legend(fontsize=8)
    ex.axhspan(-1, 1, color="0.9")
    ex.axhline(0, color="k", lw=0.5)
    ex.set_xlabel("t")
    ex.set_ylabel("(F - F_ref) / F_ref [%]")
    ex.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
