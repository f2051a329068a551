#!/usr/bin/python3
"""ParaView opens the XDMF index of an output series as a triangulated, coloured surface.

Usage: paraview_xdmf.py SPAMGUV WORKDIR [MPIEXEC]

Runs a static vesicle (2 ranks) and a dented one (1 rank, the membrane moves) with -out_file, then
runs this file again under pvpython (in xvfb-run, no display needed), which opens each .xmf with
ParaView's XDMF reader and checks, at the first and the last output:
  - the cells are triangles, 2N - 4 of them (a closed surface of N particles), and the Xdmf3 reader
    finds the same cells;
  - phi is a point array with values in the physical range, not all equal;
  - on the dented vesicle the points move between the outputs;
and renders one PNG coloured by phi. Exits 77 (ctest's SKIP_RETURN_CODE) when pvpython or
xvfb-run is not installed (Debian: apt-get install python3-paraview xvfb).
"""
import os
import shutil
import subprocess
import sys

SKIP = 77
RUN = ["-geom_radius", "5", "-mon_file", "", "-mon_progress", "0", "-out_overwrite", "-options_left"]
STATIC = ["-scene", "smooth-static-ch", "-ts_type", "beuler", "-ts_adapt_type", "none", "-ts_dt", "0.05",
          "-ts_max_time", "0.5", "-out_interval", "0.25"]
# the probes indent from t = 0 (1.5 um in 12 us): the outputs at 0, 1 and 2 us see the membrane move
DENT = ["-scene", "smooth-dent-lg", "-ts_max_time", "2", "-out_interval", "1"]


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def check_in_paraview(xmf, png, moving):
    """Runs inside pvpython."""
    from paraview import servermanager
    from paraview.simple import ColorBy, CreateView, Delete, Render, ResetCamera, SaveScreenshot, Show, XDMFReader, \
        Xdmf3ReaderS

    reader = XDMFReader(FileNames=[xmf])
    times = list(reader.TimestepValues)
    if len(times) < 2:
        fail(f"{xmf}: {len(times)} time steps")
    xyz = []
    for t in (times[0], times[-1]):
        reader.UpdatePipeline(t)
        grid = servermanager.Fetch(reader)
        n, m = grid.GetNumberOfPoints(), grid.GetNumberOfCells()
        if m <= 0 or m != 2 * n - 4:
            fail(f"{xmf} at t = {t}: {m} cells for {n} points, expected {2 * n - 4} triangles")
        kinds = {grid.GetCellType(i) for i in range(m)}
        if kinds != {5}:  # VTK_TRIANGLE
            fail(f"{xmf} at t = {t}: cell types {sorted(kinds)}, expected only triangles (5)")
        phi = grid.GetPointData().GetArray("phi")
        if phi is None or phi.GetNumberOfTuples() != n:
            fail(f"{xmf} at t = {t}: no point array phi of {n} values")
        lo, hi = phi.GetRange()
        if not -1.6 < lo < hi < 1.6:
            fail(f"{xmf} at t = {t}: phi in [{lo}, {hi}]")
        pts = grid.GetPoints()
        xyz.append([pts.GetPoint(i) for i in range(0, n, max(1, n // 50))])
        print(f"{os.path.basename(xmf)} t = {t:g} us: {m} triangles on {n} points, phi in [{lo:.3f}, {hi:.3f}]")
    moved = max(max(abs(a - b) for a, b in zip(p, q)) for p, q in zip(*xyz))
    if moving and moved < 1e-3:
        fail(f"{xmf}: the points did not move between the first and the last output ({moved:g} um)")
    if not moving and moved != 0.0:
        fail(f"{xmf}: the points of a static membrane moved by {moved:g} um")
    # the Xdmf3 readers find the same triangles on a static membrane; they skip HyperSlab items
    # (phi, mu, and the positions of a moving membrane: docs/architecture.md)
    if not moving:
        xdmf3 = Xdmf3ReaderS(FileName=[xmf])
        xdmf3.UpdatePipeline(times[-1])
        cells = xdmf3.GetDataInformation().GetNumberOfCells()
        if cells != m:
            fail(f"{xmf}: the Xdmf3 reader finds {cells} cells, the XDMF reader {m}")
    view = CreateView("RenderView")  # a view of its own: nothing of an earlier series in the picture
    view.ViewSize = [480, 360]
    view.ViewTime = times[-1]
    shown = Show(reader, view)
    ColorBy(shown, ("POINTS", "phi"))
    shown.RescaleTransferFunctionToDataRange(True)
    ResetCamera(view)
    Render(view)
    SaveScreenshot(png, view, ImageResolution=[480, 360])
    with open(png, "rb") as f:
        if f.read(8) != b"\x89PNG\r\n\x1a\n":
            fail(f"no PNG written to {png}")
    Delete(view)
    print(f"rendered {png}")


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    if p.returncode != 0 or "reached t = " not in p.stdout:
        print(p.stdout)
        fail(f"exit {p.returncode}: {' '.join(cmd)}")
    return p.stdout


def main():
    if sys.argv[1] == "--in-pvpython":  # triples XMF PNG static|moving
        args = sys.argv[2:]
        for k in range(0, len(args), 3):
            check_in_paraview(args[k], args[k + 1], args[k + 2] == "moving")
        print("ParaView checks passed")
        return
    exe, wd = sys.argv[1:3]
    mpiexec = sys.argv[3] if len(sys.argv) > 3 else "mpiexec"
    pvpython, xvfb = shutil.which("pvpython"), shutil.which("xvfb-run")
    if not pvpython or not xvfb:
        print("SKIP: pvpython or xvfb-run is not installed (apt-get install python3-paraview xvfb)")
        sys.exit(SKIP)
    wd = os.path.abspath(wd)  # the Xdmf3 reader resolves the .h5 beside an absolute .xmf path only
    os.makedirs(wd, exist_ok=True)
    checks = []
    for cmd, kind in (([mpiexec, "-n", "2", exe] + STATIC + RUN, "static"), ([exe] + DENT + RUN, "moving")):
        out = run(cmd + ["-out_file", os.path.join(wd, f"{kind}.h5")])
        if "no triangulation" in out:
            fail(f"the {kind} run fell back to points")
        checks += [os.path.join(wd, f"{kind}.xmf"), os.path.join(wd, f"{kind}.png"), kind]
    # xvfb-run's default screen has 8-bit colour, on which no OpenGL window can be made. Its -a
    # picks a free display number without a lock, so a run started at the same moment elsewhere on
    # the machine can take it: that failure ("bad X server connection") is retried.
    for attempt in range(3):
        p = subprocess.run([xvfb, "-a", "-s", "-screen 0 1024x768x24", pvpython, os.path.abspath(__file__), "--in-pvpython"]
                           + checks, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
        if "bad X server connection" not in p.stdout:
            break
        print(f"attempt {attempt + 1}: no X server, trying again")
    print(p.stdout)
    if p.returncode != 0 or "ParaView checks passed" not in p.stdout:
        fail(f"pvpython exit {p.returncode}")
    print("PASS")


if __name__ == "__main__":
    main()
