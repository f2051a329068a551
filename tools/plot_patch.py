#!/usr/bin/python3
"""phi on a flat patch at given times, one panel per (series, time).

Usage: tools/plot_patch.py OUT.png LABEL=RUN.h5 [LABEL=RUN.h5 ...] [--times T1,T2,...] [--range LO,HI]

Each RUN.h5 is a spamguv output series (-out_file) of a patch scene; a panel shows phi at the
output nearest each time (default: the first and the last), coloured on the range (default the
wells 0.3, 0.7 of the PFHub quartic).
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    args = sys.argv[1:]
    times, lo, hi = None, 0.3, 0.7
    if "--times" in args:
        k = args.index("--times")
        times = [float(x) for x in args[k + 1].split(",")]
        del args[k : k + 2]
    if "--range" in args:
        k = args.index("--range")
        lo, hi = (float(x) for x in args[k + 1].split(","))
        del args[k : k + 2]
    if len(args) < 2:
        sys.exit(__doc__)
    out, runs = args[0], [a.rsplit("=", 1) for a in args[1:]]
    series = []
    for label, path in runs:
        f = h5py.File(path, "r")
        t = f["time"][:, 0]
        want = times if times else [t[0], t[-1]]
        idx = [int(np.argmin(np.abs(t - w))) for w in want]
        series.append((label, f["static/position"][:], f["static/triangles"][:], t, f["fields/phi"], idx))
    ncol = max(len(s[5]) for s in series)
    fig, axes = plt.subplots(len(series), ncol, figsize=(3.2 * ncol, 3.2 * len(series)), squeeze=False)
    for r, (label, x, tri, t, phi, idx) in enumerate(series):
        # the periodic triangulation's triangles across the boundary would streak the picture
        span = x[:, :2].max(axis=0) - x[:, :2].min(axis=0)
        d = np.abs(x[tri][:, :, None, :2] - x[tri][:, None, :, :2]).max(axis=(1, 2))
        keep = np.all(d < 0.5 * span, axis=1)
        for c, k in enumerate(idx):
            ax = axes[r][c]
            ax.tripcolor(x[:, 0], x[:, 1], tri[keep], phi[k], shading="gouraud", vmin=lo, vmax=hi, cmap="RdBu_r")
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"{label}, t = {t[k]:g}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
