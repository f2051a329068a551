#!/usr/bin/python3
"""Work-precision plot of a -study workprecision CSV: phi error at the end time against CPU time,
log-log, one line per scheme family; failed runs are listed, not drawn.

    /usr/bin/python3 tools/plot_workprecision.py workprecision.csv -o workprecision.png [--time wall]
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", default="workprecision.png")
    ap.add_argument("--time", choices=["cpu", "wall"], default="cpu", help="cost axis (default: process CPU time)")
    ap.add_argument("--error", choices=["phi_error", "energy_error"], default="phi_error")
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["family"] != "reference"]
    if not rows:
        sys.exit("no scheme rows in " + a.csv)
    families = {}
    for r in rows:
        if r["status"] != "ok":
            print("not drawn (failed): %s: %s" % (r["scheme"], r["reason"]))
            continue
        families.setdefault(r["family"], []).append((float(r[a.time]), float(r[a.error]), r["scheme"]))
    fig, ax = plt.subplots(figsize=(6.4, 4.6), dpi=110)
    markers = "os^vD<>phX*"
    for k, (fam, pts) in enumerate(sorted(families.items())):
        pts.sort()
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], marker=markers[k % len(markers)], label=fam)
    ax.set_xlabel("%s time of TSSolve [s]" % a.time.upper() if a.time == "cpu" else "wall time of TSSolve [s]")
    ax.set_ylabel("relative L2 error of phi at the end" if a.error == "phi_error" else "relative free-energy error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    if a.title:
        ax.set_title(a.title, fontsize=9)
    fig.tight_layout()
    fig.savefig(a.output)
    print("wrote", a.output)


if __name__ == "__main__":
    main()
