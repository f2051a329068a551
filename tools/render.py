#!/usr/bin/python3
"""Pictures of spamguv runs, after the seed's Figs 1-3.

Usage:
  tools/render.py RUN.h5 [RUN.h5 ...] [-o DIR] [--time T] [--views ELEV,AZIM ...] [--pictures LIST]
      For each output series (-out_file), writes DIR/STEM-phi.png (phi at time T, default the
      last output, from several view angles: red phi = -1, white phi = +1), DIR/STEM-H.png (the
      curvature H in blue shades, dark where H is most negative) and DIR/STEM-sequence.png (phi
      at the outputs nearest to 1, 10 and 100 us and at the last one); --pictures phi,H,sequence
      picks some of them.
  tools/render.py --fig3 UNDENTED.h5 [...] DENTED.h5 [-o DIR] [--name NAME] [--h-below HB] [--views ...]
      The seed's Fig 3 pair: phi of the series side by side at time T (default the last
      output), one row per view angle (default the two probes' dents, +x and -x, facing the
      viewer), with the particles where the curvature H < HB (default -0.27 1/um) tinted blue and
      outlined by the iso-line H = HB: DIR/NAME.png (default fig3-dent). H is the run's own, the
      sum of the principal curvatures (-2/R on a sphere, more negative on a dent's rim, positive
      on its floor): /fields/H at T if the series has it, else /static/H of a static membrane;
      for a moving one (/fields/position) it is recomputed at T from the positions with the
      run's quadric estimator (-curv_estimator quadric, src/operators/curvature.cpp), since /static/H
      holds the curvature at t = 0 only.
  tools/render.py RUN.csv [RUN.csv ...] [-o DIR] [--name NAME] [--ylim LO,HI]
      Free energy against time from monitor files (-mon_file), all curves on one plot
      (CH solid, LG dashed when the file name says ch or lg): DIR/NAME.png; --labels "A;B;..."
      names the curves in the legend (default the file names).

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
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.colors import LinearSegmentedColormap, Normalize  # noqa: E402
from scipy.spatial import ConvexHull, cKDTree  # noqa: E402

PHI_MAP = LinearSegmentedColormap.from_list("phi", [(0.80, 0.05, 0.05), (1.0, 1.0, 1.0)])
H_MAP = LinearSegmentedColormap.from_list("H", [(0.02, 0.10, 0.45), (0.55, 0.75, 1.0), (0.95, 0.97, 1.0)])
LIGHT = np.array([0.4, 0.5, 0.77])
FIG3_VIEWS = ["10,75", "10,-105"]  # the +x and the -x probe's dent, seen slightly from above and the side
MARK_FILL, MARK_LINE = np.array([0.15, 0.35, 1.0]), (0.0, 0.05, 0.55)


def text(attr):
    return attr.decode() if isinstance(attr, bytes) else str(attr or "")


def load(path):
    with h5py.File(path, "r") as f:
        pos = f["static/position"][()] if "static/position" in f else f["fields/position"][-1]
        out = {"pos": pos, "time": f["time"][()].ravel(), "phi": f["fields/phi"][()]}
        if "fields/position" in f:
            out["positions"] = f["fields/position"][()]
        if "static/H" in f:
            out["H"] = f["static/H"][()]
        if "fields/H" in f:  # a series that writes H at every output
            out["H_series"] = f["fields/H"][()]
        out["scene"] = text(f.attrs.get("scene", b""))
        out["options"] = text(f.attrs.get("options", b"")).split()
    return out


def option(run, name, default):
    opts = run["options"]
    return opts[opts.index(name) + 1] if name in opts and opts.index(name) + 1 < len(opts) else default


def quadric_curvature(pos, radius):
    """H_i of the program's quadric estimator (FitLocalSurfaces in src/operators/curvature.cpp): a plane by the
    Lucy-weighted covariance of the neighbours within radius, normal outwards from the centroid,
    then a weighted quadric z(x, y); H = (1 + fy^2) fxx - 2 fx fy fxy + (1 + fx^2) fyy over g^1.5,
    the sum of the principal curvatures, -2/R on a sphere."""
    outward = pos - pos.mean(axis=0)
    h = np.zeros(len(pos))
    for i, nb in enumerate(cKDTree(pos).query_ball_point(pos, radius)):
        d = pos[nb] - pos[i]
        q = np.linalg.norm(d, axis=1) / radius
        d, q = d[q < 1], q[q < 1]
        if len(d) < 6:  # too few points for a quadric (the program keeps the plane, H = 0)
            continue
        w = (1 - q) ** 3 * (1 + 3 * q)
        c = d - w @ d / w.sum()
        vec = np.linalg.eigh((w[:, None] * c).T @ c)[1]
        e3 = vec[:, 0] if vec[:, 0] @ outward[i] >= 0 else -vec[:, 0]
        e1 = vec[:, 2]
        x, y, z = (d @ e / radius for e in (e1, np.cross(e3, e1), e3))
        sw = np.sqrt(w)
        b = sw[:, None] * np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=1)
        cf = np.linalg.lstsq(b, sw * z, rcond=None)[0]
        fx, fy, fxx, fxy, fyy = cf[1], cf[2], 2 * cf[3] / radius, cf[4] / radius, 2 * cf[5] / radius
        h[i] = ((1 + fy * fy) * fxx - 2 * fx * fy * fxy + (1 + fx * fx) * fyy) / (1 + fx * fx + fy * fy) ** 1.5
    return h


def curvature_at(run, k, path):
    """The run's H at output k and where it comes from."""
    estimator = option(run, "-curv_estimator", "density")
    if "H_series" in run:
        return run["H_series"][k], f"{estimator} estimator (/fields/H)"
    if "H" not in run:
        raise SystemExit(f"{path}: no /static/H (a run without a curvature coupling)")
    if "positions" not in run:
        return run["H"], f"{estimator} estimator (/static/H)"
    if estimator != "quadric":
        raise SystemExit(f"{path}: a moving membrane with the {estimator} estimator: H cannot be recomputed here")
    radius = float(option(run, "-curv_width", "3")) * float(option(run, "-spam_sigma", "1"))
    check = np.abs(quadric_curvature(run["positions"][0], radius) - run["H"]).max()
    if check > 1e-9:
        raise SystemExit(f"{path}: the recomputed H at t = {run['time'][0]:g} differs from /static/H by {check:.3g}")
    return quadric_curvature(run["positions"][k], radius), \
        f"quadric estimator, recomputed at t (matches /static/H at t = 0 to {check:.0e})"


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


def draw(ax, d, tri, values, cmap, norm, elev, azim, mark=None, smooth=False):
    """mark = (H, threshold): the faces' parts with H below it tinted, the iso-line drawn.
    smooth: shading interpolated from vertex normals (Gouraud), else one shade per face."""
    v = d @ rotation(elev, azim).T
    p = v[tri]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    light = LIGHT / np.linalg.norm(LIGHT)
    if smooth:  # area-weighted normals at the vertices
        vn = np.zeros_like(v)
        for c in range(3):
            np.add.at(vn, tri[:, c], n)
        vshade = 0.35 + 0.65 * np.clip(vn @ light / np.linalg.norm(vn, axis=1), 0, 1)
    n /= np.linalg.norm(n, axis=1)[:, None]
    front = n[:, 2] > 0
    order = np.argsort(p[front][:, :, 2].mean(axis=1))
    faces = tri[front][order]
    p, n, val = p[front][order], n[front][order], values[faces]
    # each face split in four at its edge midpoints, so values vary smoothly across it
    corners = [(0, 3, 5), (3, 1, 4), (5, 4, 2), (3, 4, 5)]

    def split(x):  # per-vertex values of the faces -> one value per sub-face
        x = np.concatenate([x, (x + np.roll(x, -1, axis=1)) / 2], axis=1)
        return np.stack([x[:, c].mean(axis=1) for c in corners], axis=1).ravel()

    pts = np.concatenate([p, (p + np.roll(p, -1, axis=1)) / 2], axis=1)
    sub = np.stack([pts[:, c, :2] for c in corners], axis=1).reshape(-1, 3, 2)
    rgb = cmap(norm(split(val)))[:, :3]
    if mark is not None:
        hv, thr = mark[0][faces], mark[1]
        below = split(hv) < thr
        rgb[below] = 0.45 * rgb[below] + 0.55 * MARK_FILL
    shade = split(vshade[faces]) if smooth else np.repeat(0.35 + 0.65 * np.clip(n @ light, 0, 1), 4)
    rgb *= shade[:, None]
    ax.add_collection(PolyCollection(sub, facecolors=rgb, edgecolors="none", antialiased=False))
    if mark is not None:  # the iso-line H = thr, linear along the edges of each face of the near half
        near = p[:, :, 2].mean(axis=1) > 0  # (lines go on top: a far dent's inner wall faces the viewer too)
        p, hv = p[near], hv[near]
        s = hv < thr
        a, b = [0, 1, 2], [1, 2, 0]
        cut = s[:, a] != s[:, b]
        f = np.clip((thr - hv[:, a]) / np.where(cut, hv[:, b] - hv[:, a], 1.0), 0, 1)
        cross = p[:, a, :2] + f[:, :, None] * (p[:, b, :2] - p[:, a, :2])
        two = cut.sum(axis=1) == 2
        pick = np.argsort(~cut[two], axis=1, kind="stable")[:, :2]
        seg = np.take_along_axis(cross[two], pick[:, :, None], axis=1)
        ax.add_collection(LineCollection(seg, colors=[MARK_LINE], linewidths=1.1))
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


def render_fig3(paths, outdir, name, time, views, thr):
    """The seed's Fig 3: undented and dented phi side by side, H < thr marked."""
    if len(paths) < 2:
        raise SystemExit("--fig3 takes two or more output series: the undented run(s), then the dented one")
    width = 3.5 * len(paths) + 1.2
    fig, axes = plt.subplots(len(views), len(paths), figsize=(width, 3.7 * len(views) + 0.7), dpi=90, squeeze=False)
    fig.subplots_adjust(left=0.01, right=1 - 1.15 / width, bottom=0.01, top=1 - 0.8 / fig.get_figheight(), wspace=0.02,
                        hspace=0.1)
    for col, path in enumerate(paths):
        run = load(path)
        k = len(run["time"]) - 1 if time is None else int(np.argmin(np.abs(run["time"] - time)))
        pos = run["positions"][k] if "positions" in run else run["pos"]
        h, source = curvature_at(run, k, path)
        d, tri = triangulate(pos)
        phi = run["phi"][k]
        marked = h < thr
        u = np.abs(d[:, 0]) / np.linalg.norm(d, axis=1)
        near = u > np.cos(np.radians(30))
        print(f"{path}: t = {run['time'][k]:.4g} us, H from {source}: {marked.sum()} of {len(h)} particles with "
              f"H < {thr:g} (H in [{h.min():.3f}, {h.max():.3f}]), {(marked & near).sum()} of them within 30 deg of "
              f"the x axis; mean phi there {phi[marked].mean() if marked.any() else float('nan'):.3f}, "
              f"phi < 0 for {(phi[marked] < 0).mean() if marked.any() else float('nan'):.0%}")
        for row, (elev, azim) in enumerate(views):
            ax = axes[row, col]
            draw(ax, d, tri, phi, PHI_MAP, Normalize(-1, 1), elev, azim, mark=(h, thr), smooth=True)
            probe0 = option(run, "-probe", "") in ("0", "false", "no")
            head = (f"{run['scene'] or os.path.basename(path)}{' -probe 0' if probe0 else ''}, "
                    f"t = {run['time'][k]:.4g} us\n"
                    f"{marked.sum()} particles with H < {thr:g}; H: {source.split(',')[0]}\n") if row == 0 else ""
            ax.set_title(f"{head}elev {elev:g}, azim {azim:g}", fontsize=8)
    fig.suptitle(f"phi (red -1, white +1) with H < {thr:g} 1/um in blue (outlined)", fontsize=9)
    cax = fig.add_axes([1 - 1.05 / width, 0.3, 0.15 / width, 0.4])
    fig.colorbar(plt.cm.ScalarMappable(norm=Normalize(-1, 1), cmap=PHI_MAP), cax=cax, label="phi")
    save(fig, os.path.join(outdir, f"{name}.png"))


def render_energy(paths, outdir, name, ylim, labels=None):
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
        label = labels[paths.index(path)] if labels else stem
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
    ap.add_argument("--views", nargs="+", default=None,
                    help="view angles ELEV,AZIM [deg] (default 20,30 20,150 90,0; with --fig3 %s)" % " ".join(FIG3_VIEWS))
    ap.add_argument("--name", default=None, help="name of the free-energy plot (energy) or of the --fig3 picture (fig3-dent)")
    ap.add_argument("--labels", default=None, help="legend names of the free-energy curves, separated by ;")
    ap.add_argument("--fig3", action="store_true", help="the .h5 files are Fig 3's undented run(s), then the dented one")
    ap.add_argument("--h-below", type=float, default=-0.27, help="--fig3 marks the particles with H below this [1/um]")
    ap.add_argument("--ylim", default=None, help="LO,HI of the free-energy axis; curves that leave it say where")
    ap.add_argument("--pictures", default="phi,H,sequence", help="which pictures of a series: phi, H, sequence")
    a = ap.parse_args()
    os.makedirs(a.outdir, exist_ok=True)
    views = [tuple(float(x) for x in v.split(",")) for v in a.views or (FIG3_VIEWS if a.fig3 else ["20,30", "20,150", "90,0"])]
    series = [f for f in a.files if f.endswith((".h5", ".hdf5"))]
    if a.fig3:
        render_fig3(series, a.outdir, a.name or "fig3-dent", a.time, views, a.h_below)
    else:
        for f in series:
            render_series(f, a.outdir, a.time, views, a.pictures.split(","))
    csvs = [f for f in a.files if f.endswith(".csv")]
    if csvs:
        labels = a.labels.split(";") if a.labels else None
        if labels and len(labels) != len(csvs):
            raise SystemExit(f"--labels names {len(labels)} curves, but {len(csvs)} monitor files are given")
        render_energy(csvs, a.outdir, a.name or "energy", [float(x) for x in a.ylim.split(",")] if a.ylim else None, labels)


if __name__ == "__main__":
    main()
