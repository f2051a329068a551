#!/usr/bin/python3
"""Spherical-harmonic reference solver for PFHub benchmark 1d (Cahn-Hilliard on a sphere).

What it solves
--------------
On the sphere of radius r = 100,

    dc/dt = M Lap_S mu,   mu = f'(c) - kappa Lap_S c,   f(c) = rho_s (c - c_a)^2 (c_b - c)^2,
    rho_s = 5, c_a = 0.3, c_b = 0.7, kappa = 2, M = 5,
    c0 = 0.5 + 0.05 [cos 8th cos 15ph + (cos 12th cos 10ph)^2 + cos(2.5th - 1.5ph) cos(7th - 2ph)],
    th = acos(z/r), ph = atan2(y, x) in (-pi, pi]  (ph = +pi on the cut y = 0, x < 0).

Space: real spherical harmonics up to degree L (triangular truncation),
c = sum_{l, m >= 0} Re[b_lm Lam_lm(cos th) e^{i m ph}], Lam_lm the associated Legendre functions
normalised to int_{-1}^{1} Lam_lm^2 dx = 1; Lap_S Y_lm = -l(l+1)/r^2 Y_lm exactly. The nonlinear
term f'(c) is evaluated on a Gauss-Legendre x uniform grid of (nlat, nlon) points and analysed
back; with the default --grid 2 (nlat = 2L+2, nlon = 4L+4) the cubic f'(c) is projected without
aliasing, and the quartic f(c) of the energy is integrated exactly (nlat is rounded up to even:
the transforms use the parity of Lam_lm about the equator).

Initial condition. c0 is not smooth: cos(2.5th - 1.5ph) is not 2 pi periodic, so c0 jumps across
the half-meridian ph = +-pi, and the cos(15 ph), cos(10 ph) factors make c0 discontinuous at the
poles. Its continuum F(0) is infinite, and any discretisation starts from some regularisation of it.
  --ic project (default): b_lm of the continuum c0 (its L2 projection on degree <= L), by
       Gauss-Legendre quadrature in x on --ic-nlat nodes and the trapezoidal rule in ph on --ic-nlon
       points with the average of the two one-sided values on the cut. This is the limit that every
       point-sampling method (the FEM at its vertices, spamguv at its particles) approaches as its
       resolution grows.
  --ic sample: c0 sampled on the run's own Gauss grid and analysed (an aliased start, for
       comparison only).

Time: the linearly stabilised split A = -M K2 (kappa K2 + S) (implicit), N(c) = -M K2 [f'(c) - S c]
(explicit), K2 = l(l+1)/r^2, by variable-step SBDF2 on the fixed step schedule of
tools/pfhub1a_spectral.py (geometric pieces between the output times, dt = 0.00125 t clipped to
[0.0125, 4]; --dt-scale 0.5 halves every step); the first step is second order by Richardson
extrapolation of IMEX-Euler steps dt and two dt/2. The l = 0 mode (the mean of c) has K2 = 0 and
is left exactly unchanged. The output times 1, 5, ..., 1e4 are hit exactly.

Energy: F = int f(c) dA (grid quadrature, exact for the degree-4L integrand at --grid 2)
+ kappa/2 sum_lm l(l+1) |b_lm|^2 w_m (Parseval, w_0 = 2 pi, w_m = pi).

Command lines (one core each; docs/data/pfhub1d_reference.txt lists the runs used):
    /usr/bin/python3 tools/pfhub1d_spectral.py --L 256 --out l256.txt
    /usr/bin/python3 tools/pfhub1d_spectral.py --L 384 --out l384.txt
    /usr/bin/python3 tools/pfhub1d_spectral.py --L 384 --dt-scale 0.5 --out l384_dt.txt
Options: --L, --grid, --dt-scale, --tmax, --S, --ic, --ic-nlat, --ic-nlon, --out.
Output: one line per output time: time energy mean_c min_c max_c dt_last steps wall_s
(the --out file is rewritten at each output time, so a stopped run keeps what it reached).
"""
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import math
import sys
import time

import numpy as np

from pfhub1a_spectral import KAPPA, MOB, OUT_TIMES, df_bulk, f_bulk, run_pieces, schedule

R = 100.0


def c0_expr(th, ph):
    return 0.5 + 0.05 * (np.cos(8 * th) * np.cos(15 * ph)
                         + (np.cos(12 * th) * np.cos(10 * ph)) ** 2
                         + np.cos(2.5 * th - 1.5 * ph) * np.cos(7 * th - 2 * ph))


def legendre_block(m, L, x):
    """Lam_lm(x) for l = m..L as an array (len(x), L + 1 - m), int_{-1}^{1} Lam_lm^2 = 1."""
    s = np.sqrt(np.maximum(0.0, 1.0 - x * x))
    # Lam_mm = sqrt(1/2) prod_{k=1}^m sqrt((2k+1)/(2k)) s, in logs so that it underflows cleanly
    logp = 0.5 * math.log(0.5) + sum(0.5 * math.log((2 * k + 1) / (2 * k)) for k in range(1, m + 1))
    with np.errstate(divide="ignore"):
        lmm = np.exp(logp + m * np.log(s)) if m > 0 else np.full_like(x, math.sqrt(0.5))
    out = np.empty((x.size, L + 1 - m))
    out[:, 0] = lmm
    if L > m:
        out[:, 1] = math.sqrt(2 * m + 3) * x * lmm
    for l in range(m + 2, L + 1):
        a = math.sqrt((4.0 * l * l - 1.0) / (l * l - m * m))
        b = math.sqrt(((l - 1.0) ** 2 - m * m) / (4.0 * (l - 1.0) ** 2 - 1.0))
        out[:, l - m] = a * (x * out[:, l - m - 1] - b * out[:, l - m - 2])
    return out


class Sphere:
    """Transforms between b_lm (list over m of complex arrays, l = m..L) and a Gauss grid."""

    def __init__(self, L, nlat, nlon):
        if nlon < 2 * L + 2 or nlat % 2:
            raise ValueError("need nlon >= 2L + 2 and an even nlat")
        self.L, self.nlat, self.nlon = L, nlat, nlon
        self.x, self.g = np.polynomial.legendre.leggauss(nlat)
        # Lam_lm(-x) = (-1)^(l-m) Lam_lm(x): only the northern nodes (x > 0) are stored, and each
        # transform works on the even and odd parts, which halves its memory traffic.
        h = nlat // 2
        self.north = slice(h, nlat)
        self.south = slice(h - 1, None, -1) if h > 0 else slice(0, 0)
        xn, gn = self.x[h:], self.g[h:]
        self.Pe, self.Po, self.PgeT, self.PgoT = [], [], [], []
        for m in range(L + 1):
            P = legendre_block(m, L, xn)
            self.Pe.append(np.ascontiguousarray(P[:, 0::2]))
            self.Po.append(np.ascontiguousarray(P[:, 1::2]))
            self.PgeT.append(np.ascontiguousarray((P[:, 0::2] * gn[:, None]).T))
            self.PgoT.append(np.ascontiguousarray((P[:, 1::2] * gn[:, None]).T))
        self.fac = np.array([1.0] + [2.0] * L)  # b_lm = fac_m sum_k g_k Lam_lm(x_k) C_m(x_k)
        self.K2 = [np.arange(m, L + 1) * (np.arange(m, L + 1) + 1.0) / R ** 2 for m in range(L + 1)]
        self.wm = np.array([2.0 * np.pi] + [np.pi] * L)
        self.ntrans = 0

    def to_grid(self, b):
        self.ntrans += 1
        X = np.zeros((self.nlat, self.nlon // 2 + 1), dtype=complex)
        for m in range(self.L + 1):
            e = self.Pe[m] @ b[m][0::2]
            o = self.Po[m] @ b[m][1::2] if b[m].size > 1 else 0.0
            X[self.north, m] = e + o
            X[self.south, m] = e - o
        X[:, 1:] *= 0.5
        return np.fft.irfft(X, n=self.nlon, axis=1) * self.nlon

    def to_spec(self, c):
        self.ntrans += 1
        C = np.fft.rfft(c, axis=1) / self.nlon
        plus, minus = C[self.north] + C[self.south], C[self.north] - C[self.south]
        out = []
        for m in range(self.L + 1):
            v = np.empty(self.L + 1 - m, dtype=complex)
            v[0::2] = self.PgeT[m] @ plus[:, m]
            v[1::2] = self.PgoT[m] @ minus[:, m]
            out.append(self.fac[m] * v)
        return out

    def grid_integral(self, v):
        """int over the sphere of radius R of grid values v."""
        return R * R * (2.0 * np.pi / self.nlon) * float(self.g @ v.sum(axis=1))


def project_initial_condition(L, nlat_f, nlon_f):
    """b_lm (l <= L) of the continuum c0 by fine quadrature (cut values averaged)."""
    if nlon_f % 2:
        raise ValueError("--ic-nlon must be even")
    x, g = np.polynomial.legendre.leggauss(nlat_f)
    th = np.arccos(x)[:, None]
    ph = 2.0 * np.pi * np.arange(nlon_f) / nlon_f
    ph = np.where(ph > np.pi, ph - 2.0 * np.pi, ph)[None, :]
    vals = c0_expr(th, ph)
    j = nlon_f // 2  # ph = +pi exactly: the average of the one-sided limits
    vals[:, j] = 0.5 * (c0_expr(th[:, 0], np.pi) + c0_expr(th[:, 0], -np.pi))
    C = np.fft.rfft(vals, axis=1)[:, :L + 1] / nlon_f
    b = []
    for m in range(L + 1):
        P = legendre_block(m, L, x)
        b.append((1.0 if m == 0 else 2.0) * ((P * g[:, None]).T @ C[:, m]))
    return b


def sample_initial_condition(sph):
    th = np.arccos(sph.x)[:, None]
    ph = 2.0 * np.pi * np.arange(sph.nlon) / sph.nlon
    ph = np.where(ph > np.pi, ph - 2.0 * np.pi, ph)[None, :]
    return sph.to_spec(c0_expr(th, ph))


class Solver:
    def __init__(self, sph, S):
        self.sph, self.S = sph, S
        self.A = [-MOB * k2 * (KAPPA * k2 + S) for k2 in sph.K2]

    def nonlinear(self, b):
        fp = self.sph.to_spec(df_bulk(self.sph.to_grid(b)))
        return [-MOB * k2 * (f - self.S * v) for k2, f, v in zip(self.sph.K2, fp, b)]

    def euler(self, b, Nb, dt):
        return [(v + dt * n) / (1.0 - dt * a) for v, n, a in zip(b, Nb, self.A)]

    def first_step(self, b, dt):
        """IMEX Euler at dt and twice at dt/2, Richardson-extrapolated (second order)."""
        Nb = self.nonlinear(b)
        one = self.euler(b, Nb, dt)
        half = self.euler(b, Nb, 0.5 * dt)
        two = self.euler(half, self.nonlinear(half), 0.5 * dt)
        return [2.0 * t - o for t, o in zip(two, one)], Nb

    def sbdf2_step(self, b, b_old, N_old, dt, dt_old):
        w = dt / dt_old
        Nb = self.nonlinear(b)
        d = (1.0 + 2.0 * w) / (1.0 + w)
        new = [((1.0 + w) * v - (w * w / (1.0 + w)) * vo + dt * ((1.0 + w) * n - w * no)) / (d - dt * a)
               for v, vo, n, no, a in zip(b, b_old, Nb, N_old, self.A)]
        return new, Nb

    def energy(self, b):
        c = self.sph.to_grid(b)
        bulk = self.sph.grid_integral(f_bulk(c))
        grad = 0.5 * KAPPA * sum(self.sph.wm[m] * float(np.sum(k2 * R * R * np.abs(v) ** 2))
                                 for m, (k2, v) in enumerate(zip(self.sph.K2, b)))
        mean = float(b[0][0].real) / math.sqrt(2.0)
        return bulk + grad, mean, float(c.min()), float(c.max())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--L", type=int, default=256, help="largest spherical-harmonic degree")
    ap.add_argument("--grid", type=float, default=2.0,
                    help="nlat >= grid L + 1 (even), nlon = 2 nlat (2: alias-free cubic)")
    ap.add_argument("--dt-scale", type=float, default=1.0, help="time step multiplier")
    ap.add_argument("--tmax", type=float, default=10000.0, help="last output time")
    ap.add_argument("--S", type=float, default=1.0, help="linear stabilisation moved into A")
    ap.add_argument("--dt-min", type=float, default=0.0125)
    ap.add_argument("--dt-rate", type=float, default=0.00125)
    ap.add_argument("--dt-max", type=float, default=4.0)
    ap.add_argument("--ic", choices=["project", "sample"], default="project")
    ap.add_argument("--ic-nlat", type=int, default=2048, help="--ic project: Gauss nodes in x")
    ap.add_argument("--ic-nlon", type=int, default=8192, help="--ic project: points in ph")
    ap.add_argument("--out", default=None, help="also write the table to this file")
    args = ap.parse_args()
    if args.L < 8 or args.grid < 1.0 or args.dt_scale <= 0:
        sys.exit("pfhub1d_spectral.py: need --L >= 8, --grid >= 1, --dt-scale > 0")

    t_setup = time.perf_counter()
    nlat = 2 * int(math.ceil((args.grid * args.L + 1) / 2))  # even, >= grid L + 1
    sph = Sphere(args.L, nlat, 2 * nlat)
    if args.ic == "project":
        b = project_initial_condition(args.L, args.ic_nlat, args.ic_nlon)
    else:
        b = sample_initial_condition(sph)
    solver = Solver(sph, args.S)
    t_setup = time.perf_counter() - t_setup
    times = [t for t in OUT_TIMES if t <= args.tmax + 1e-12]
    pieces = schedule(times, args.dt_min, args.dt_rate, args.dt_max, args.dt_scale)

    lines = []

    def emit(s):
        print(s, flush=True)
        lines.append(s)
        if args.out:
            with open(args.out, "w") as fh:
                fh.write("\n".join(lines) + "\n")

    emit(f"# pfhub1d_spectral.py L={args.L} nlat={nlat} nlon={2 * nlat} grid={args.grid:g} "
         f"dt_scale={args.dt_scale:g} S={args.S:g} dt_min={args.dt_min:g} dt_rate={args.dt_rate:g} "
         f"dt_max={args.dt_max:g} ic={args.ic} ic_nlat={args.ic_nlat} ic_nlon={args.ic_nlon} "
         f"setup_s={t_setup:.1f}")
    emit(f"# command: {' '.join(sys.argv)}")
    emit("# time energy mean_c min_c max_c dt_last steps wall_s")
    hist = {"b": None, "N": None, "dt": None}  # the last state, N(last state) and step

    def step(b, dt):
        if hist["b"] is None:
            new, hist["N"] = solver.first_step(b, dt)
        else:
            new, hist["N"] = solver.sbdf2_step(b, hist["b"], hist["N"], dt, hist["dt"])
        hist["b"], hist["dt"] = b, dt
        return new

    steps, wall = run_pieces(pieces, times, b, step, solver.energy,
                             lambda s: bool(np.all(np.isfinite(s[0]))), emit)
    emit(f"# total steps {steps}, transforms {sph.ntrans}, wall {wall:.1f} s")


if __name__ == "__main__":
    main()
