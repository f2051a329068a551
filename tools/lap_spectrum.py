#!/usr/bin/python3
"""The spectrum of an assembled SPAM Laplacian against the sphere's.

Usage: lap_spectrum.py SPAMGUV WORKDIR [spamguv options...]

Runs SPAMGUV for one tiny step with the given options (scene, N, sigma, Laplacian), exporting L
(-spam_lap_view binary) and the positions (-out_file), then computes every eigenvalue of L
(dense, so N up to a few thousand) and prints, for a few bounds Lambda, how many eigenvalues
have |lambda| < Lambda against the number of spherical harmonics with l(l+1)/R^2 < Lambda
(Weyl's count on the sphere), the three eigenvalues after the constant's, and how well L maps
the coordinate functions (l = 1) to -2/R^2 times themselves.

    tools/lap_spectrum.py build/spamguv /tmp/spec -scene smooth-static-ch
    tools/lap_spectrum.py build/spamguv /tmp/spec -scene smooth-static-ch -spam_laplacian brookshaw

It also prints where the spectrum lies in the complex plane: the largest |Im lambda| / |Re lambda|
over the nonzero eigenvalues and how many have |Im| > |Re|. With --ch=M,KAPPA,VPP as the first
option after WORKDIR it prints the rightmost eigenvalue M lambda (VPP - KAPPA lambda) of the CH
Jacobian at a uniform state with V'' = VPP, over the nonzero eigenvalues lambda of L:

    tools/lap_spectrum.py build/spamguv /tmp/spec --ch=5,2,1.6 -scene pfhub1d -geom_n 2562 -spam_laplacian corrected
"""
import os
import subprocess
import sys

import h5py
import numpy as np
import scipy.sparse as sp

MAT_CLASSID = 1211216


def read_petsc_aij(path):
    """A PETSc binary (big-endian) AIJ matrix as a scipy CSR matrix."""
    with open(path, "rb") as f:
        header = np.fromfile(f, dtype=">i4", count=4)
        if header.size < 4 or header[0] != MAT_CLASSID:
            raise ValueError(f"{path} does not start with a PETSc matrix")
        m, n, nz = (int(v) for v in header[1:])
        lengths = np.fromfile(f, dtype=">i4", count=m)
        cols = np.fromfile(f, dtype=">i4", count=nz)
        vals = np.fromfile(f, dtype=">f8", count=nz)
    if cols.size != nz or vals.size != nz:
        raise ValueError(f"{path} is truncated")
    indptr = np.concatenate(([0], np.cumsum(lengths)))
    return sp.csr_matrix((vals.astype(float), cols.astype(np.int64), indptr), shape=(m, n))


def export(exe, wd, opts):
    """Runs exe for one step with opts; returns (L, positions)."""
    os.makedirs(wd, exist_ok=True)
    exe = os.path.abspath(exe) if os.path.exists(exe) else exe  # the run's directory is wd
    lap, h5 = os.path.join(wd, "L.bin"), os.path.join(wd, "state.h5")
    cmd = [exe] + list(opts) + ["-ts_max_time", "1e-3", "-ts_dt", "1e-4", "-ts_max_steps", "1", "-mon_progress", "0", "-mon_file", "",
                                "-spam_lap_view", "binary:" + lap, "-out_file", h5, "-out_overwrite"]
    subprocess.run(cmd, check=True, cwd=wd, stdout=subprocess.DEVNULL)
    with h5py.File(h5, "r") as f:
        x = f["static/position"][()]
    return read_petsc_aij(lap), x


def weyl(bound, radius):
    """Spherical harmonics with l(l+1)/R^2 < bound."""
    lmax = int(np.floor((-1.0 + np.sqrt(1.0 + 4.0 * bound * radius * radius)) / 2.0 - 1e-12))
    return (lmax + 1) ** 2


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    exe, wd, opts = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3:]
    ch = None
    if opts and opts[0].startswith("--ch="):
        ch = [float(v) for v in opts[0][5:].split(",")]
        opts = opts[1:]
    lap, x = export(exe, wd, opts)
    n = lap.shape[0]
    radius = np.linalg.norm(x, axis=1).mean()
    w = np.linalg.eigvals(lap.toarray())
    lam = np.sort(-w.real)
    print(f"N = {n}, R = {radius:.4g} um, {lap.nnz / n:.1f} entries per row, largest |imag| {np.abs(w.imag).max():.1e}")
    print(f"eigenvalues 2-4: {', '.join(f'{-v:.5g}' for v in lam[1:4])} 1/um^2 (sphere: {-2 / radius**2:.5g}); "
          f"largest magnitude {lam[-1]:.4g} 1/um^2")
    res = [np.linalg.norm(lap @ x[:, d] + 2 / radius**2 * x[:, d]) / np.linalg.norm(2 / radius**2 * x[:, d]) for d in range(3)]
    print(f"||L x + 2 x / R^2|| / ||2 x / R^2|| for x, y, z: {', '.join(f'{r:.3g}' for r in res)}")
    nz = w[np.abs(w) > 1e-9 * np.abs(w).max()]
    ratio = np.abs(nz.imag) / np.abs(nz.real)
    print(f"complex plane: largest |Im|/|Re| {ratio.max():.3g}, {int(np.sum(ratio > 1))} of {nz.size} nonzero eigenvalues with |Im| > |Re|")
    if ch:
        m, kappa, vpp = ch
        rates = m * nz * (vpp - kappa * nz)
        k = np.argmax(rates.real)
        print(f"CH Jacobian at V'' = {vpp:g}: rightmost eigenvalue {rates[k].real:.4g}{rates[k].imag:+.2g}i 1/us "
              f"(from lambda = {nz[k].real:.4g}{nz[k].imag:+.3g}i)")
    print("| Lambda [1/um^2] | eigenvalues with abs < Lambda | spherical harmonics with l(l+1)/R^2 < Lambda |")
    print("|---|---|---|")
    for bound in (0.05, 0.2, 1.0):
        print(f"| {bound:g} | {int(np.sum(lam < bound))} | {weyl(bound, radius)} |")


if __name__ == "__main__":
    main()
