#!/usr/bin/python3
"""Pictures of spamguv runs, after the seed's Figs 1-3.

Usage:
  tools/render.py RUN.h5 [RUN.h5 ...] [-o DIR] [--time T] [--views ELEV,AZIM ...] [--pictures LIST]
      For each output series (-out_file), writes DIR/STEM-phi.png (phi at time T, default the
      last output, from several view angles: red phi = -1, white phi = +1), DIR/STEM-H.png (the
      curvature H in blue shades, dark where H is most negative) and DIR/STEM-sequence.png (phi
      at the outputs nearest to 1, 10 and 100 us and at the last one); --pictures phi,H,sequence
      picks some of them.
  tools/render.py RUN.csv [RUN.csv ...] [-o DIR] [--name NAME] [--ylim LO,HI]
      Free energy against time from monitor files (-mon_file), all curves on one plot
      (CH solid, LG dashed when the file name says ch or lg): DIR/NAME.png.

The membrane is drawn as a surface: the particles are triangulated through the convex hull of
their directions from the centroid (every particle is a vertex, dents included), faces facing away
are culled, the rest painted back to front with Lambert shading.
"""
import argparse
import csv
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from matplotlib.colors import LinearSegmentedColormap, Normalize  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402

PHI_MAP = LinearSegmentedColormap.from_list("phi", [(0.80, 0.05, 0.05), (1.0, 1.0, 1.0)])
H_MAP = LinearSegmentedColormap.from_list("H", [(0.02, 0.10, 0.45), (0.55, 0.75, 1.0), (0.95, 0.97, 1.0)])
LIGHT = np.array([0.4, 0.5, 0.77])


def load(path):
    with h5py.File(path, "r") as f:
        pos = f["static/position"][()] if "static/position" in f else f["fields/position"][-1]
        out = {"pos": pos, "time": f["time"][()].ravel(), "phi": f["fields/phi"][()]}
        if "static/H" in f:
            out["H"] = f["static/H"][()]
        out["scene"] = f.attrs.get("scene", b"").decode() if isinstance(f.attrs.get("scene", b""), bytes) else ""
    return out


def triangulate(pos):
    d = pos - pos.mean(axis=0)
    tri = ConvexHull(d / np.linalg.norm(d, axis=1)[:, None]).simplices
    # orient every face outwards
    c = d[tri].mean(axis=1)
    n = np.cross(d[tri[:, 1]] - d[tri[:, 0]], d[tri[:, 2]] - d[tri[:, 0]])
    flip = (n * c).sum(axis=1) < 0
    tri[flip] = tri[flip][:, ::-1]
    return d, tri


def rotation(elev, azim):
    a, e = np.radians(azim), np.radians(elev)
    rz = np.array([[np.cos(a), np.sin(a), 0], [-np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.sin(e), np.cos(e)], [0, -np.cos(e), np.sin(e)]])
    return rx @ rz  # view space: x right, y up, z towards the viewer


def draw(ax, d, tri, values, cmap, norm, elev, azim):
    v = d @ rotation(elev, azim).T
    p = v[tri]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    front = n[:, 2] > 0
    order = np.argsort(p[front][:, :, 2].mean(axis=1))
    p, n, val = p[front][order], n[front][order], values[tri[front][order]]
    shade = 0.35 + 0.65 * np.clip(n @ (LIGHT / np.linalg.norm(LIGHT)), 0, 1)
    # each face split in four at its edge midpoints, so values vary smoothly across it
    corners = [(0, 3, 5), (3, 1, 4), (5, 4, 2), (3, 4, 5)]
    pts = np.concatenate([p, (p + np.roll(p, -1, axis=1)) / 2], axis=1)
    vals = np.concatenate([val, (val + np.roll(val, -1, axis=1)) / 2], axis=1)
    sub = np.stack([pts[:, c, :2] for c in corners], axis=1).reshape(-1, 3, 2)
    subval = np.stack([vals[:, c].mean(axis=1) for c in corners], axis=1).ravel()
    rgb = cmap(norm(subval))[:, :3] * np.repeat(shade, 4)[:, None]
    ax.add_collection(PolyCollection(sub, facecolors=rgb, edgecolors="none", antialiased=False))
    r = np.abs(v[:, :2]).max() * 1.03
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.axis("off")


def panels(count, colourbar):
    width = 2.7 * count + (1.0 if colourbar else 0.0)
    fig, axes = plt.subplots(1, count, figsize=(width, 3.0), dpi=80)
    fig.subplots_adjust(left=0.01, right=1 - (1.0 / width if colourbar else 0.01), bottom=0.01, top=0.86, wspace=0.03)
    return fig, np.atleast_1d(axes)


def save(fig, path):
    fig.savefig(path)
    plt.close(fig)
    print(f"wrote {path} ({os.path.getsize(path) // 1024} kB)")


def views_figure(path, d, tri, values, cmap, norm, views, title, label):
    fig, axes = panels(len(views), True)
    for ax, (elev, azim) in zip(axes, views):
        draw(ax, d, tri, values, cmap, norm, elev, azim)
        ax.set_title(f"elev {elev:g}, azim {azim:g}", fontsize=8)
    fig.suptitle(title, fontsize=9)
    cax = fig.add_axes([1 - 0.85 / fig.get_figwidth(), 0.12, 0.12 / fig.get_figwidth(), 0.65])
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax, label=label)
    save(fig, path)


def render_series(path, outdir, time, views, pictures):
    run = load(path)
    stem = os.path.splitext(os.path.basename(path))[0]
    d, tri = triangulate(run["pos"])
    k = len(run["time"]) - 1 if time is None else int(np.argmin(np.abs(run["time"] - time)))
    t = run["time"][k]
    norm = Normalize(-1, 1)
    if "phi" in pictures:
        views_figure(os.path.join(outdir, f"{stem}-phi.png"), d, tri, run["phi"][k], PHI_MAP, norm, views,
                     f"{stem}: phi at t = {t:.4g} us", "phi")
    if "H" in run and "H" in pictures:
        lo, hi = np.percentile(run["H"], [2, 98])
        views_figure(os.path.join(outdir, f"{stem}-H.png"), d, tri, run["H"], H_MAP, Normalize(lo, hi), views,
                     f"{stem}: curvature H", "H [1/um]")
    if "sequence" not in pictures:
        return
    # the outputs nearest to 1, 10, 100 us and the last
    targets = [s for s in (1.0, 10.0, 100.0) if s < run["time"][-1]] + [run["time"][-1]]
    picks = sorted({int(np.argmin(np.abs(run["time"] - s))) for s in targets})
    fig, axes = panels(len(picks), False)
    for ax, j in zip(axes, picks):
        draw(ax, d, tri, run["phi"][j], PHI_MAP, norm, *views[0])
        ax.set_title(f"t = {run['time'][j]:.4g} us", fontsize=8)
    fig.suptitle(f"{stem}: phi over time (red -1, white +1), elev {views[0][0]:g}, azim {views[0][1]:g}", fontsize=9)
    save(fig, os.path.join(outdir, f"{stem}-sequence.png"))


def render_energy(paths, outdir, name, ylim):
    fig, ax = plt.subplots(figsize=(6.0, 3.8), dpi=90)
    colours = {}
    for path in paths:
        with open(path) as f:
            rows = list(csv.DictReader(f))
        t = np.array([float(r["time"]) for r in rows])
        e = np.array([float(r["energy"]) for r in rows])
        stem = os.path.splitext(os.path.basename(path))[0]
        family = stem.replace("-ch", "").replace("-lg", "")
        colours.setdefault(family, f"C{len(colours)}")
        style = "--" if "-lg" in stem else "-"
        keep = t > 0
        label = stem
        out = (e < ylim[0]) | (e > ylim[1]) if ylim else np.zeros(len(e), bool)
        if out.any():
            label += f" (off the plot at t = {t[out].min():.4g}-{t[out].max():.4g} us, E up to {e[out].max():.3g})" if e[out].max() > ylim[1] else f" (below the plot at t = {t[out].min():.4g}-{t[out].max():.4g} us)"
        ax.plot(t[keep], e[keep], style, color=colours[family], label=label)
    ax.set_xscale("log")
    if ylim:
        ax.set_ylim(*ylim)
    ax.set_xlabel("t [us]")
    ax.set_ylabel("free energy E* (scaled)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, os.path.join(outdir, f"{name}.png"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+", help="output series (.h5) and/or monitor files (.csv)")
    ap.add_argument("-o", "--outdir", default=".", help="directory of the PNG files")
    ap.add_argument("--time", type=float, default=None, help="time of the phi view [us] (default: the last output)")
    ap.add_argument("--views", nargs="+", default=["20,30", "20,150", "90,0"], help="view angles ELEV,AZIM [deg]")
    ap.add_argument("--name", default="energy", help="name of the free-energy plot")
    ap.add_argument("--ylim", default=None, help="LO,HI of the free-energy axis; curves that leave it say where")
    ap.add_argument("--pictures", default="phi,H,sequence", help="which pictures of a series: phi, H, sequence")
    a = ap.parse_args()
    os.makedirs(a.outdir, exist_ok=True)
    views = [tuple(float(x) for x in v.split(",")) for v in a.views]
    for f in a.files:
        if f.endswith((".h5", ".hdf5")):
            render_series(f, a.outdir, a.time, views, a.pictures.split(","))
    csvs = [f for f in a.files if f.endswith(".csv")]
    if csvs:
        render_energy(csvs, a.outdir, a.name, [float(x) for x in a.ylim.split(",")] if a.ylim else None)


if __name__ == "__main__":
    main()
