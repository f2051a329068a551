#!/usr/bin/env python3
"""Determinism checks.

  determinism.py repeat EXE WORKDIR ARGS...   the same run twice gives bitwise the same final phi
  determinism.py ranks CSV1 CSV2 [conserved]  the monitor files of a 1- and a 2-rank run of a scene
                                              agree to solver tolerance in every row (time, energy
                                              and its parts, phi range): the scenes' TS tolerance
                                              1e-3 relative. The preconditioners differ with the
                                              rank count (ILU on one rank, block Jacobi ILU on two),
                                              so each Newton solve stops at a different iterate
                                              within 0.1 of that tolerance, and the steps carry
                                              these differences on; with 'conserved' (CH) both keep
                                              sum phi to 1e-10
"""
import csv
import os
import subprocess
import sys

import h5py
import numpy as np


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def repeat(exe, wd, args):
    os.makedirs(wd, exist_ok=True)
    phis = []
    for k in range(2):
        out = os.path.join(wd, f"phi{k}.h5")
        if os.path.exists(out):
            os.remove(out)
        p = subprocess.run([exe] + args + ["-phi_final_view", f"hdf5:{out}"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if p.returncode != 0:
            print(p.stdout)
            fail(f"exit {p.returncode}")
        with h5py.File(out, "r") as f:
            phis.append(np.array(f["phi"][()]))
    if phis[0].shape != phis[1].shape or not np.array_equal(phis[0], phis[1]):
        fail(f"two runs differ: largest difference {np.abs(phis[0] - phis[1]).max():.3e}")
    print(f"PASS: two runs agree bitwise ({phis[0].size} values)")


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def ranks(a, b, conserved):
    ra, rb = rows(a), rows(b)
    if len(ra) != len(rb):
        fail(f"{len(ra)} rows against {len(rb)}: the step sequences differ")
    cols = ["time", "energy", "mixing", "demixing", "coupling", "phi_min", "phi_max"]
    worst = 0.0
    for x, y in zip(ra, rb):
        for c in cols:
            u, v = float(x[c]), float(y[c])
            worst = max(worst, abs(u - v) / max(1.0, abs(u)))
    # both runs keep the total composition to round-off
    for r in (ra[-1], rb[-1]) if conserved else ():
        if abs(float(r["composition_drift"])) > 1e-10:
            fail(f"composition drift {r['composition_drift']}")
    if worst > 1e-3:
        fail(f"1 and 2 ranks differ by {worst:.2e} (relative) in {cols}")
    print(f"PASS: 1 and 2 ranks agree to {worst:.1e} over {len(ra)} rows")


if __name__ == "__main__":
    if sys.argv[1] == "repeat":
        repeat(sys.argv[2], sys.argv[3], sys.argv[4:])
    elif sys.argv[1] == "ranks":
        ranks(sys.argv[2], sys.argv[3], len(sys.argv) > 4 and sys.argv[4] == "conserved")
    else:
        fail(f"unknown mode {sys.argv[1]}")
