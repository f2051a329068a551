#!/usr/bin/python3
"""Whole-program checks of the HDF5 output, the XDMF index and checkpoint/restart.

Usage: output_driver.py CASE SPAMGUV WORKDIR [MPIEXEC]
  xdmf         a short run; every dataset the XDMF references is read and checked, and
               tools/render.py draws the series
  ranks        the same run on 1 and 2 ranks gives the same datasets (to round-off)
  kill         a fixed-step run killed with SIGKILL after a checkpoint, restarted, equals an
               uninterrupted run bitwise (final phi, the whole output series, the monitor file
               but for its wall times)
  bdf          an adaptive BDF run stopped after some steps and restarted matches an uninterrupted
               run to the time-integration tolerance
  failed-write a checkpoint that cannot be written mid-run stops the run with a clear message and
               leaves the previous checkpoint readable
  nan          a NaN injected into the right-hand side at t = 1 us stops the run with the reason
               (the step falls below -comp_dt_min);
               the checkpoint before it is intact and a restart from it runs on
  disk-full    a file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored: writes fail with EFBIG as on a
               full disk) stops a restarted run whose series outgrows it, and then one whose
               checkpoint does, each with a clear message; the series keeps its earlier outputs
               and the checkpoint its last good state
  files        writes the files of the bad-input cases of -restart: a checkpoint, an output series
               (not a checkpoint), a truncated checkpoint and one whose phi holds a NaN
  lapview      -spam_lap_view binary:FILE exports the assembled Laplacian: tools/lap_spectrum.py reads
               it back as an N x N matrix with zero row sums that maps the coordinates (l = 1) to
               about -2/R^2 times themselves, the same on 2 ranks as on 1
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import h5py
import numpy as np

SMALL = ["-scene", "smooth-static-ch", "-geom_radius", "5", "-mon_file", "", "-mon_progress", "0", "-options_left"]
FIXED = ["-ts_type", "beuler", "-ts_adapt_type", "none", "-ts_dt", "0.01"]


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


# Each run here takes seconds. One still going after this long has hung: its threads' stacks
# (and those of its child processes) are printed before it is killed, and the case fails.
RUN_LIMIT = float(os.environ.get("SPAMGUV_RUN_LIMIT", "300"))  # [s]


def descendants(pid):
    """The processes below pid (an mpiexec's ranks, a singleton's orted), from /proc."""
    parent = {}
    for d in os.listdir("/proc"):
        try:
            with open(f"/proc/{d}/stat") as f:
                parent[int(d)] = int(f.read().rsplit(")", 1)[1].split()[1])
        except (ValueError, OSError, IndexError):
            pass
    out, todo = [], [pid]
    while todo:
        kids = [c for c, q in parent.items() if q == todo[0]]
        out += kids
        todo = todo[1:] + kids
    return out


def report_hang(p, cmd, waited):
    state = "running" if p.poll() is None else f"exited with {p.returncode}, its output pipe still open"
    print(f"HUNG: no end after {waited:.0f} s ({state}): {' '.join(cmd)}")
    gdb = shutil.which("gdb")
    for pid in [p.pid] + descendants(p.pid):
        try:
            with open(f"/proc/{pid}/cmdline") as f:
                print(f"--- process {pid}: {f.read().replace(chr(0), ' ')}")
        except OSError:
            continue
        if gdb:
            bt = subprocess.run([gdb, "-batch", "-nx", "-p", str(pid), "-ex", "thread apply all bt 40"],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=120).stdout
            print("\n".join(l for l in bt.splitlines() if l.startswith(("#", "Thread"))))
        else:
            print("(gdb is not installed: no backtrace)")
    for pid in descendants(p.pid) + [p.pid]:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


def fail_if_overdue(p, cmd, start):
    """For a loop that polls a running p: past RUN_LIMIT since start, reports the hang and fails."""
    if time.time() - start > RUN_LIMIT:
        report_hang(p, cmd, RUN_LIMIT)
        fail("a run hung")


def finish(p, cmd):
    """Waits for p (started with its output piped) and returns its output; a hang fails the case."""
    try:
        out, _ = p.communicate(timeout=RUN_LIMIT)
    except subprocess.TimeoutExpired:
        report_hang(p, cmd, RUN_LIMIT)
        try:
            out, _ = p.communicate(timeout=10)
            print(out)
        except subprocess.TimeoutExpired:
            pass
        fail("a run hung")
    return out


def run(cmd, expect_ok=True, **kw):
    q = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)
    out = finish(q, cmd)
    p = subprocess.CompletedProcess(cmd, q.returncode, out)
    if any(s in p.stdout for s in ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error: ")):
        print(p.stdout)
        fail(f"sanitizer report: {' '.join(cmd)}")
    if expect_ok and (p.returncode != 0 or "There are no unused options" not in p.stdout):
        print(p.stdout)
        fail(f"exit {p.returncode}: {' '.join(cmd)}")
    return p


def hyperslab_or_dataset(item, base):
    """Values a DataItem stands for: an HDF reference or a HyperSlab of one."""
    dims = [int(d) for d in item.get("Dimensions").split()]
    if item.get("ItemType") == "HyperSlab":
        sel, ref = list(item)
        start, stride, count = np.array(sel.text.split(), dtype=int).reshape(3, -1)
        data = hyperslab_or_dataset(ref, base)
        index = tuple(slice(a, a + s * c, s) for a, s, c in zip(start, stride, count))
        values = data[index]
        if list(values.shape) != list(count):
            fail(f"hyperslab {start} {count} outside a dataset of shape {data.shape}")
    else:
        if item.get("Format") != "HDF":
            fail("expected HDF data items")
        fname, path = item.text.strip().split(":", 1)
        with h5py.File(os.path.join(base, fname), "r") as f:
            if path not in f:
                fail(f"{item.text.strip()} is not in the file")
            values = f[path][()]
        if list(values.shape) != dims:
            fail(f"{item.text.strip()}: shape {values.shape}, the XDMF says {dims}")
    if int(np.prod(values.shape)) != int(np.prod(dims)):
        fail(f"data item of {values.size} values, Dimensions {dims}")
    return values


def check_triangles(topo, base, n):
    """A Triangle topology of a closed vesicle: 2N - 4 triangles of distinct particles, each edge
    shared by two triangles that run along it in opposite directions (a closed surface, turned
    one way throughout)."""
    if topo.get("TopologyType") != "Triangle":
        fail(f"topology is {topo.get('TopologyType')}, not Triangle")
    m = int(topo.get("NumberOfElements"))
    tri = hyperslab_or_dataset(topo.find("DataItem"), base)
    if tri.shape != (m, 3) or m != 2 * n - 4:
        fail(f"{tri.shape} triangles for {n} particles, expected ({2 * n - 4}, 3)")
    if tri.min() < 0 or tri.max() >= n or np.any(tri[:, 0] == tri[:, 1]) or np.any(tri[:, 1] == tri[:, 2]) \
            or np.any(tri[:, 2] == tri[:, 0]):
        fail("a triangle with a particle index outside 0..N-1 or twice the same particle")
    edges = {tuple(e) for e in tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)}
    if len(edges) != 3 * m or any((b, a) not in edges for a, b in edges):
        fail("the triangles are not a closed surface turned one way")


def check_xdmf(xmf, fields):
    """Parses the XDMF, reads every dataset it references; returns the times of its grids."""
    base = os.path.dirname(xmf)
    root = ET.parse(xmf).getroot()
    coll = root.find("Domain/Grid")
    if coll.get("GridType") != "Collection" or coll.get("CollectionType") != "Temporal":
        fail("the top grid is not a temporal collection")
    grids = coll.findall("Grid")
    h5 = None
    times = []
    for g in grids:
        times.append(float(g.find("Time").get("Value")))
        topo = g.find("Topology")
        xyz = hyperslab_or_dataset(g.find("Geometry/DataItem"), base).reshape(-1, 3)
        n = xyz.shape[0]
        if not np.all(np.isfinite(xyz)):
            fail("geometry does not give N finite points")
        check_triangles(topo, base, n)
        names = []
        for a in g.findall("Attribute"):
            v = hyperslab_or_dataset(a.find("DataItem"), base)
            width = 3 if a.get("AttributeType") == "Vector" else 1
            if v.size != n * width or not np.all(np.isfinite(v)):
                fail(f"attribute {a.get('Name')} has {v.size} values for {n} points")
            names.append(a.get("Name"))
        if sorted(names) != sorted(fields):
            fail(f"attributes {names}, expected {fields}")
        h5 = h5 or topo.find("DataItem").text.split(":")[0]
    with h5py.File(os.path.join(base, h5), "r") as f:
        stored = f["time"][()].ravel()
        if not np.array_equal(stored, np.array(times)):
            fail(f"XDMF times {times} differ from /time {stored}")
        for name in ("version", "revision", "options", "ranks"):
            if name not in f.attrs:
                fail(f"provenance attribute {name} missing")
    if any(b <= a for a, b in zip(times, times[1:])):
        fail(f"times not increasing: {times}")
    return times


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out


def case_xdmf(exe, wd, mpiexec):
    h5 = os.path.join(wd, "series.h5")
    run([exe] + SMALL + FIXED + ["-ts_max_time", "1", "-out_file", h5, "-out_interval", "0.3", "-out_overwrite"])
    times = check_xdmf(os.path.join(wd, "series.xmf"), ["rho", "H", "phi", "mu"])
    expected = [0.0, 0.3, 0.6, 0.9, 1.0]
    if not np.allclose(times, expected, atol=1e-9):
        fail(f"output times {times}, expected {expected}")
    d = datasets(h5)
    n = d["static/position"].shape[0]
    shapes = {"fields/phi": (5, n), "fields/mu": (5, n), "time": (5, 1), "static/rho": (n,), "static/H": (n,),
              "static/triangles": (2 * n - 4, 3)}
    for k, s in shapes.items():
        if d[k].shape != s:
            fail(f"{k}: shape {d[k].shape}, expected {s}")
    print(f"XDMF with {len(times)} grids of {n} points; every referenced dataset read")
    render = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "render.py")
    subprocess.run([sys.executable, render, h5, "-o", wd], check=True)
    for pic in ("phi", "H", "sequence"):
        with open(os.path.join(wd, f"series-{pic}.png"), "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail(f"tools/render.py wrote no PNG for {pic}")
    print("tools/render.py drew the series")


def case_ranks(exe, wd, mpiexec):
    # solves converged far below the output's comparison tolerance, so that the inexact Newton and
    # the rank-dependent preconditioners (ILU against block Jacobi) do not show
    tight = ["-ksp_rtol", "1e-13", "-snes_rtol", "1e-12", "-comp_newton_tol", "0"]
    opts = SMALL + FIXED + tight + ["-ts_max_time", "0.5", "-out_interval", "0.25", "-out_overwrite"]
    one, two = os.path.join(wd, "np1.h5"), os.path.join(wd, "np2.h5")
    run([exe] + opts + ["-out_file", one])
    run([mpiexec, "-n", "2", exe] + opts + ["-out_file", two])
    a, b = datasets(one), datasets(two)
    if sorted(a) != sorted(b):
        fail(f"datasets differ: {sorted(a)} vs {sorted(b)}")
    for k in a:
        if a[k].shape != b[k].shape:
            fail(f"{k}: shapes {a[k].shape} and {b[k].shape}")
        err = np.abs(a[k] - b[k]).max() / max(1.0, np.abs(a[k]).max())
        if err > 1e-10:
            fail(f"{k}: 1 and 2 ranks differ by {err:.2e}")
        print(f"{k} {a[k].shape}: largest difference {err:.1e}")
    with h5py.File(two, "r") as f:
        if f.attrs["ranks"] != 2:
            fail("the 2-rank file does not say ranks = 2")
    check_xdmf(os.path.join(wd, "np2.xmf"), ["rho", "H", "phi", "mu"])


def checkpoint_time(path):
    try:
        with h5py.File(path, "r") as f:
            return float(f.attrs["time"])
    except (OSError, KeyError):
        return -1.0


def interrupted(exe, wd, opts, stop_at, mode):
    """Runs until the checkpoint passes stop_at, stops it (kill -9 or -ts_max_steps), restarts."""
    ck, series = os.path.join(wd, "ck.h5"), os.path.join(wd, "run.h5")
    for f in (ck, series):
        if os.path.exists(f):
            os.remove(f)
    base = [exe] + opts + ["-checkpoint_file", ck, "-checkpoint_interval", "0.5", "-out_file", series]
    if mode == "kill":
        p = subprocess.Popen(base, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        start = time.time()
        while checkpoint_time(ck) < stop_at:
            if p.poll() is not None:
                fail("the run ended before it could be killed")
            fail_if_overdue(p, base, start)
            time.sleep(0.02)
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        print(f"killed with SIGKILL after the checkpoint at t = {checkpoint_time(ck):g} us")
    else:
        run(base + ["-ts_max_steps", str(stop_at)])
        print(f"stopped after {stop_at} steps at t = {checkpoint_time(ck):g} us")
    final = os.path.join(wd, "restarted_final.h5")
    out = run(base + ["-restart", ck, "-phi_final_view", f"hdf5:{final}"]).stdout
    if "the output series continues" not in out:
        fail("the restart did not continue the output series")
    return final, series


def case_kill(exe, wd, mpiexec):
    opts = SMALL + FIXED + ["-ts_max_time", "4", "-out_interval", "0.25"]
    ref_final, ref_series = os.path.join(wd, "ref_final.h5"), os.path.join(wd, "ref.h5")
    ref_csv, csv = os.path.join(wd, "ref.csv"), os.path.join(wd, "run.csv")
    run([exe] + opts + ["-mon_file", ref_csv, "-out_file", ref_series, "-out_overwrite", "-phi_final_view", f"hdf5:{ref_final}"])
    final, series = interrupted(exe, wd, opts + ["-mon_file", csv], 1.5, "kill")
    if not np.array_equal(datasets(ref_final)["phi"], datasets(final)["phi"]):
        fail("the restarted final phi is not bitwise equal to the uninterrupted run's")
    rows = [[r.rsplit(",", 1)[0] for r in open(f).read().split()] for f in (ref_csv, csv)]  # all but the wall column
    if rows[0] != rows[1]:
        fail("the monitor file of the restarted run differs from the uninterrupted run's")
    a, b = datasets(ref_series), datasets(series)
    for k in a:
        if not np.array_equal(a[k], b[k]):
            fail(f"series dataset {k} differs from the uninterrupted run's")
    check_xdmf(os.path.join(wd, "run.xmf"), ["rho", "H", "phi", "mu"])
    print(f"final phi, the {a['time'].shape[0]} outputs of the series and the {len(rows[0]) - 1} monitor rows are bitwise equal")


def case_bdf(exe, wd, mpiexec):
    opts = SMALL + ["-ts_max_time", "20", "-out_interval", "5", "-out_overwrite"]
    ref_final = os.path.join(wd, "bdf_ref_final.h5")
    run([exe] + opts + ["-phi_final_view", f"hdf5:{ref_final}"])
    final, _ = interrupted(exe, wd, opts, 40, "steps")
    a, b = datasets(ref_final)["phi"], datasets(final)["phi"]
    err = np.linalg.norm(a - b) / np.linalg.norm(a)
    print(f"relative L2 difference of the final phi: {err:.2e} (-ts_rtol 1e-3)")
    if not 0 < err < 5e-3:
        fail("the restarted BDF run is not within the time-integration tolerance")


def case_failed_write(exe, wd, mpiexec):
    ck = os.path.join(wd, "fw.h5")
    for f in (ck, ck + ".tmp"):
        if os.path.isdir(f):
            os.rmdir(f)
        elif os.path.exists(f):
            os.remove(f)
    cmd = [exe] + SMALL + FIXED + ["-ts_max_time", "4", "-checkpoint_file", ck, "-checkpoint_interval", "0.5"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    start = time.time()
    while checkpoint_time(ck) < 0:
        if p.poll() is not None:
            fail("the run ended before its first checkpoint was seen")
        fail_if_overdue(p, cmd, start)
        time.sleep(0.02)
    while True:  # a directory in the way of the next FILE.tmp
        try:
            os.mkdir(ck + ".tmp")
            break
        except FileExistsError:
            time.sleep(0.001)
    before = checkpoint_time(ck)
    out = finish(p, cmd)
    os.rmdir(ck + ".tmp")
    if p.returncode == 0:
        fail("the run went on although its checkpoint could not be written")
    # the directory is caught by the check before the write ("cannot write"), or, when it appears
    # between that check and the file's creation, by the guarded write itself ("writing ... failed")
    if (f"Option -checkpoint_file: cannot write {ck}.tmp" not in out
            and f"Option -checkpoint_file: writing {ck}.tmp failed" not in out):
        print(out)
        fail("no clear message about the failed checkpoint")
    after = checkpoint_time(ck)
    if not 0 < after < 4 or after < before:
        fail(f"the previous checkpoint is not intact (time {after})")
    print(f"stopped with exit {p.returncode}; the checkpoint at t = {after:g} us is intact")


def case_nan(exe, wd, mpiexec):
    ck = os.path.join(wd, "nan.h5")
    if os.path.exists(ck):
        os.remove(ck)
    cmd = [exe] + SMALL + ["-ts_max_time", "3", "-checkpoint_file", ck, "-checkpoint_interval", "0.5", "-test_fault_nan_time", "1"]
    p = run(cmd, expect_ok=False)
    if p.returncode == 0:
        fail("the run went on past non-finite values")
    # every step past t = 1 fails, so the steps shrink towards t = 1 until -comp_dt_min stops the run
    if "The run stopped at t = 1. us" not in p.stdout or "below -comp_dt_min" not in p.stdout:
        print(p.stdout)
        fail("no clear message about where and why the run stopped")
    t = checkpoint_time(ck)
    if not 0.5 <= t <= 1.0:
        fail(f"the last good checkpoint is not intact (time {t})")
    run([exe] + SMALL + ["-ts_max_time", "1.5", "-restart", ck])
    print(f"stopped with exit {p.returncode} at t = 1 us; the checkpoint at t = {t:g} us restarts")


def limited(cmd, limit_bytes):
    """Runs cmd with its files limited to limit_bytes; OpenMPI starts without its helper daemon,
    whose session files the limit would break."""
    import resource

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    env = dict(os.environ, OMPI_MCA_ess_singleton_isolated="1")
    return run(cmd, expect_ok=False, preexec_fn=limit, env=env)


def series_times(path):
    with h5py.File(path, "r") as f:
        return [float(t) for t in np.ravel(f["time"][()])]


def case_disk_full(exe, wd, mpiexec):
    ck, series = os.path.join(wd, "ck.h5"), os.path.join(wd, "run.h5")
    for f in (ck, series, ck + ".tmp"):
        if os.path.exists(f):
            os.remove(f)
    out = ["-out_file", series, "-out_interval", "0.1", "-checkpoint_file", ck, "-checkpoint_interval", "0.5"]
    run([exe] + SMALL + FIXED + ["-ts_max_time", "1"] + out)
    before, t_ck = series_times(series), checkpoint_time(ck)
    size = os.path.getsize(series)
    # the series may grow by about 20 kB more, the checkpoint (10 kB) fits
    p = limited([exe] + SMALL + FIXED + ["-ts_max_time", "4", "-restart", ck] + out, size + 20000)
    if p.returncode == 0:
        fail("the run went on although its output series could not be written")
    if f"Option -out_file: writing {series} failed" not in p.stdout or "the series keeps its" not in p.stdout:
        print(p.stdout)
        fail("no clear message about the failed output")
    after = series_times(series)
    if after[: len(before)] != before or len(after) <= len(before) or after != sorted(after):
        fail(f"the series lost earlier outputs: {len(before)} before, times now {after}")
    t_after = checkpoint_time(ck)
    if not t_ck <= t_after < 4:
        fail(f"the checkpoint is not intact (time {t_after})")
    # now a limit below the checkpoint's size: its FILE.tmp fails, the last good one stays
    p = limited([exe] + SMALL + FIXED + ["-ts_max_time", "4", "-restart", ck, "-checkpoint_file", ck,
                                         "-checkpoint_interval", "0.5"], 4000)
    if p.returncode == 0:
        fail("the run went on although its checkpoint could not be written")
    if f"Option -checkpoint_file: writing {ck}.tmp failed" not in p.stdout or "is as it was" not in p.stdout:
        print(p.stdout)
        fail("no clear message about the failed checkpoint")
    if checkpoint_time(ck) != t_after:
        fail(f"the last good checkpoint changed (time {checkpoint_time(ck)}, was {t_after})")
    run([exe] + SMALL + FIXED + ["-ts_max_time", "4", "-restart", ck])
    print(f"series: {len(before)} outputs before, {len(after)} after the failed write; the checkpoint at t = {t_after:g} us "
          "survived both failures and restarts")


def case_files(exe, wd, mpiexec):
    ck, series, cut = (os.path.join(wd, f) for f in ("ck.h5", "series.h5", "truncated.h5"))
    for f in (ck, series):
        if os.path.exists(f):
            os.remove(f)
    run([exe] + SMALL + FIXED + ["-ts_max_time", "0.05", "-checkpoint_file", ck, "-out_file", series])
    with open(ck, "rb") as f:
        data = f.read()
    with open(cut, "wb") as f:
        f.write(data[: len(data) // 2])
    nan = os.path.join(wd, "nan.h5")  # a checkpoint whose phi holds a NaN
    shutil.copyfile(ck, nan)
    with h5py.File(nan, "r+") as f:
        f["phi"][3] = np.nan
    print(f"wrote {ck}, {series} and {cut} ({len(data) // 2} of {len(data)} bytes)")


def case_lapview(exe, wd, mpiexec):
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
    import lap_spectrum

    exe = os.path.abspath(exe)
    mats = []
    for ranks in (1, 2):
        sub = os.path.join(wd, f"np{ranks}")
        for op in ("seed", "corrected"):
            launcher = [mpiexec, "-n", "2", exe] if ranks == 2 else [exe]
            lap, x = lap_spectrum.export(launcher[0], sub, launcher[1:] + SMALL[:4] + ["-spam_laplacian", op])
            n = x.shape[0]
            if lap.shape != (n, n):
                fail(f"{op}: exported L is {lap.shape}, expected ({n}, {n})")
            scale = np.abs(lap.diagonal()).max()
            rows = np.abs(lap @ np.ones(n)).max()
            if rows > 1e-12 * scale:
                fail(f"{op}: row sums of the exported L reach {rows:.2e} (diagonal up to {scale:.2e})")
            radius = np.linalg.norm(x, axis=1).mean()
            rq = [x[:, d] @ (lap @ x[:, d]) / (x[:, d] @ x[:, d]) * radius**2 / -2.0 for d in range(3)]
            # the seed's two-step operator is 15-30% low at rho* = 2 (docs/studies.md); the corrected one is within 0.2% here
            lo = 0.6 if op == "seed" else 0.99
            if not all(lo < r < 1.0 + (1.0 - lo) for r in rq):
                fail(f"{op}: Rayleigh quotients of x, y, z are {rq} x (-2/R^2)")
            print(f"{ranks} rank(s), {op}: {n} x {n}, {lap.nnz} entries, row sums below {rows:.1e}, "
                  f"Rayleigh quotients of x, y, z {', '.join(f'{r:.4f}' for r in rq)} x (-2/R^2)")
            mats.append(lap)
    for k in range(2):
        diff = np.abs((mats[k] - mats[k + 2]).toarray()).max()
        if diff > 1e-12 * np.abs(mats[k].diagonal()).max():
            fail(f"the matrix from 2 ranks differs from 1 rank's by {diff:.2e}")
    print("the 2-rank matrices equal the 1-rank ones")


def case_times(exe, wd, mpiexec):
    """The series lands on the multiples of -out_interval and on the end, adaptive or fixed, static
    or with a moving membrane (whose TS solves in coupling intervals)."""
    runs = {"adaptive": SMALL + ["-ts_max_time", "20"],
            "fixed 0.3": SMALL + ["-ts_type", "beuler", "-ts_adapt_type", "none", "-ts_dt", "0.3", "-ts_max_time", "20"],
            "dent": SMALL + ["-scene", "smooth-dent-ch", "-ts_max_time", "20"],
            "end 21.5": SMALL + ["-ts_max_time", "21.5"]}
    for name, opts in runs.items():
        h5 = os.path.join(wd, "times.h5")
        p = run([exe] + opts + ["-out_file", h5, "-out_interval", "5", "-out_overwrite"])
        got = datasets(h5)["time"].ravel()
        want = [0, 5, 10, 15, 20] + ([21.5] if name == "end 21.5" else [])
        if len(got) != len(want) or np.abs(got - want).max() > 1e-9:
            fail(f"{name}: the series times are {list(got)}, not {want}")
        if name.startswith("fixed"):
            steps = int(re.search(r"in (\d+) steps", p.stdout).group(1))
            if steps != 68:  # 0.3 us steps, each of the 4 outputs shortens one, none is lost
                fail(f"{name}: {steps} steps, expected 68 (the fixed step is restored after an output)")
        print(f"{name}: series times {list(got)}")


if __name__ == "__main__":
    case, exe, wd = sys.argv[1:4]
    mpiexec = sys.argv[4] if len(sys.argv) > 4 else "mpiexec"
    os.makedirs(wd, exist_ok=True)
    {"xdmf": case_xdmf, "ranks": case_ranks, "kill": case_kill, "bdf": case_bdf, "failed-write": case_failed_write, "nan": case_nan,
     "disk-full": case_disk_full, "files": case_files, "lapview": case_lapview, "times": case_times}[case](exe, wd, mpiexec)
    print("PASS")
