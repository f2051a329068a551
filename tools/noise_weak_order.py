#!/usr/bin/python3
"""Stationary bias of the noisy implicit midpoint rule against the exact Boltzmann average.

Usage: tools/noise_weak_order.py [path/to/spamguv] [dt list, default 0.8,0.4,0.2,0.1] [T, default 2000]

Landau-Ginzburg without a composition-stat and with kappa = 1e-9 on the flat square lattice (h = 1,
every W_i = 1) makes the particles independent one-dimensional diffusions in the PFHub quartic
V = 5 (c - 0.3)^2 (0.7 - c)^2 at kT = 2e-3 (barrier 4 kT). The time average of the demixing energy
per particle, <V>, is compared with the exact Boltzmann average int V exp(-V/kT) / int exp(-V/kT)
(numpy quadrature, independent of the program) at each fixed step; the table gives the bias, its
statistical error (batch means) and the observed order between successive steps.
"""
import csv
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

KT, SIDE = 2e-3, 50
EXTRA = os.environ.get("NOISE_EXTRA", "").split()


def potential(c):
    return 5.0 * (c - 0.3) ** 2 * (0.7 - c) ** 2


def exact_mean_v():
    c = np.linspace(-0.5, 1.5, 400001)
    w = np.exp(-potential(c) / KT)
    return float(np.sum(potential(c) * w) / np.sum(w))


def run(exe, dt, tmax, path):
    opts = ["-scene", "pfhub1a", "-geom_patch_side", str(SIDE), "-geom_n", str(SIDE * SIDE),
            "-comp_dynamics", "lg", "-comp_gamma", "1", "-comp_stat", "none", "-fe_kappa", "1e-9",
            "-init_type", "expression", "-init_expression", "0.3", "-ts_type", os.environ.get("NOISE_TS", "theta"),
            "-ts_adapt_type", "none", "-ts_dt", str(dt), "-ts_max_time", str(tmax),
            "-ts_rtol", "1e-9", "-ts_atol", "1e-9", "-comp_noise_kT", str(KT),
            "-comp_range_margin", "-1", "-ts_time_span", f"0,{tmax}"] + EXTRA + ["-mon_progress", "0", "-mon_file", path]
    subprocess.run([exe] + opts, check=True, stdout=subprocess.DEVNULL)
    rows = list(csv.DictReader(open(path)))
    if int(rows[-1]["rejections"]) > 0:  # a retried step is shorter, and so are all after it
        return None, int(rows[-1]["rejections"])
    t = np.array([float(r["time"]) for r in rows])
    v = np.array([float(r["demixing"]) for r in rows]) / (SIDE * SIDE)
    v = v[t > 50.0]  # the wells are reached within a few us; 50 us of burn-in
    batches = np.array_split(v, 20)
    means = np.array([b.mean() for b in batches])
    return v.mean(), means.std(ddof=1) / math.sqrt(len(means))


def main():
    exe = sys.argv[1] if len(sys.argv) > 1 else "build/spamguv"
    dts = [float(x) for x in (sys.argv[2] if len(sys.argv) > 2 else "0.8,0.4,0.2,0.1").split(",")]
    tmax = float(sys.argv[3]) if len(sys.argv) > 3 else 2000.0
    exact = exact_mean_v()
    print(f"exact <V> = {exact:.6e} (kT = {KT}; the harmonic value kT/2 = {KT / 2:.6e})")
    print("| dt [us] | <V> | bias / exact | standard error / exact | order |")
    print("|---|---|---|---|---|")
    last = None
    with tempfile.TemporaryDirectory() as tmp:
        for dt in dts:
            mean, se = run(exe, dt, tmax, os.path.join(tmp, "m.csv"))
            if mean is None:
                print(f"| {dt:g} | {se} steps rejected (Newton failed): not a fixed step | | | |")
                continue
            bias = (mean - exact) / exact
            order = ""
            if last is not None and abs(bias) > 0 and abs(last[1]) > 0:
                order = f"{math.log(abs(last[1]) / abs(bias)) / math.log(last[0] / dt):.2f}"
            print(f"| {dt:g} | {mean:.6e} | {bias:+.4e} | {se / exact:.1e} | {order} |", flush=True)
            last = (dt, bias)


if __name__ == "__main__":
    main()
