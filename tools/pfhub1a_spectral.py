#!/usr/bin/python3
"""Independent reference solver for PFHub benchmark 1a (spinodal decomposition, periodic square).

Solves the Cahn-Hilliard equation on [0,200) x [0,200), periodic:

    dc/dt = div(M grad mu),   mu = f'(c) - kappa lap(c),
    f(c)  = rho_s (c - c_a)^2 (c_b - c)^2,   rho_s = 5, c_a = 0.3, c_b = 0.7, kappa = 2, M = 5,
    c0    = 0.5 + 0.01 [cos(0.105 x) cos(0.11 y) + (cos(0.13 x) cos(0.087 y))^2
                        + cos(0.025 x - 0.15 y) cos(0.07 x - 0.02 y)]

with c0 sampled at the grid points x_i = i h, y_j = j h, h = 200/n (c0 is not periodic; the jump
at x, y = 0 ~ 200 is part of the benchmark and is sampled as is).

Space: Fourier pseudo-spectral (rfft2), Laplacian symbol -|k|^2 (Nyquist modes included, no
dealiasing). With --scheme fd5 the Laplacian symbol is that of the 5-point finite-difference
stencil, (2 cos(kx h) - 2)/h^2 + (2 cos(ky h) - 2)/h^2, everywhere (mu, the k^4 term, the
mobility divergence) -- i.e. exactly the 5-point FD semi-discretisation, solved in Fourier space.

Time: the stabilised split (K2 = symbol of -lap, S = 1 by default)
    L = -M K2 (kappa K2 + S)   (implicit / exact),   N(c) = -M K2 FFT[f'(c) - S c]   (explicit),
integrated by variable-step SBDF2 (default: BDF2 on L, second-order extrapolation of N, the
first step by ETDRK4) or, with --integrator etdrk4, by ETDRK4 (Cox & Matthews 2002, coefficients
by the contour integral of Kassam & Trefethen 2005). ETDRK4 shows strong order reduction here
(about 2nd order, errors similar to SBDF2 at equal dt for 4x the FFTs), so SBDF2 is the default.
S = 0.5 made SBDF2 blow up at dt ~ 1; S = 1 is stable to dt = 8 at least.
Step schedule (fixed, no feedback): each output interval is cut into geometric pieces (ratio
<= 1.5) and each piece is run with a constant dt = (piece length)/N_steps,
N_steps = ceil(N_base/dt_scale), N_base = ceil(length/dt_target(piece start)),
dt_target(t) = clip(dt_rate t, dt_min, dt_max) (defaults 0.00125 t, 0.0125 .. 4; 8000 steps to
t = 1e4). --dt-scale 0.5 therefore exactly halves every step. The outputs t = 1, 5, ..., 1e4 are
piece ends, so they are hit exactly. The mean of c is the k = 0 mode, which L and N leave
exactly unchanged (the printed mean_c moves only by round-off of the inverse FFT).

Initial condition: by default sampled at the grid's own points x_i = i h (the benchmark). Because
c0 jumps across x, y = 0 ~ 200, point samples differ from the continuum c0 at O(h) (even their
mean does), and late-time F is very sensitive to that: n = 256, 384, 512 follow one coarsening
path, n = 1024 and the continuum limit another, 1-2% apart at t >= 200
(docs/data/pfhub1a_reference.txt). Hence:
  --ic-fine NF  projects the continuum c0 on the --n grid's modes (Fourier coefficients by the
                trapezoidal rule on NF x NF, one-sided values averaged on the jump lines): the
                h -> 0 limit of the benchmark, used for the reference (NF = 4096);
  --ic-n N0     samples c0 on the N0 x N0 grid and Fourier-interpolates it to --n, so that one
                fixed discrete initial state can be grid-converged (e.g. --ic-n 200, the h = 1
                lattice of the fd5 run);
  --ic-offset   samples at (i + offset) h (0.5: cell centres, a midpoint rule, O(h^2)).

Energy: F = h^2 sum_grid f(c) + kappa/2 (h^2/n^2) sum_k K2 |c_k|^2 (Parseval over all modes; for
fd5 this equals -kappa/2 sum c (L5 c) h^2, the matching discrete gradient energy).

Command lines (one core; docs/data/pfhub1a_reference.txt lists every run it used):
    OMP_NUM_THREADS=1 /usr/bin/python3 tools/pfhub1a_spectral.py --n 512 --ic-fine 4096 --dt-scale 0.5  # ref
    OMP_NUM_THREADS=1 /usr/bin/python3 tools/pfhub1a_spectral.py --n 512 --ic-fine 4096   # time check
    OMP_NUM_THREADS=1 /usr/bin/python3 tools/pfhub1a_spectral.py --n 256 --ic-fine 4096 --dt-scale 0.5  # grid
    OMP_NUM_THREADS=1 /usr/bin/python3 tools/pfhub1a_spectral.py --n 512                  # point-sampled
    OMP_NUM_THREADS=1 /usr/bin/python3 tools/pfhub1a_spectral.py --scheme fd5 --n 200     # 5-point FD
    OMP_NUM_THREADS=1 /usr/bin/python3 tools/pfhub1a_spectral.py --n 512 --ic-n 200       # fd5's IC, spectral
Options: --n, --dt-scale, --tmax (stop at the last output time <= tmax), --scheme spectral|fd5,
--integrator sbdf2|etdrk4, --S, --dt-min/--dt-rate/--dt-max, --ic-fine, --ic-n, --ic-offset,
--out FILE.
Output: one line per output time: time energy mean_c min_c max_c dt_last steps wall_s.
"""
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse
import math
import sys
import time

import numpy as np

LBOX = 200.0
RHO, CA, CB, KAPPA, MOB = 5.0, 0.3, 0.7, 2.0, 5.0
OUT_TIMES = [1, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000]


def c0_expr(x, y):
    return 0.5 + 0.01 * (np.cos(0.105 * x) * np.cos(0.11 * y)
                         + (np.cos(0.13 * x) * np.cos(0.087 * y)) ** 2
                         + np.cos(0.025 * x - 0.15 * y) * np.cos(0.07 * x - 0.02 * y))


def initial_condition(n, offset=0.0):
    """c0 sampled at x_i = (i + offset) h, y_j = (j + offset) h, h = 200/n; axis 0 = x."""
    h = LBOX / n
    x = ((np.arange(n) + offset) * h)[:, None]
    y = ((np.arange(n) + offset) * h)[None, :]
    return c0_expr(x, y)


def initial_condition_projected(n, n_fine, block=256):
    """The continuum c0 on [0,200)^2 (jumps included) projected on the modes |k_x|, |k_y| < n/2.

    The Fourier coefficients are computed by the trapezoidal rule on the n_fine x n_fine grid,
    i.e. with the average of the one-sided values on the lines x = 0 and y = 0 (the four-corner
    average at the origin): O(h_fine^2) for the low modes, against O(h) for point samples.
    The Nyquist row and column of the n grid are set to zero.
    """
    if n_fine < n:
        raise ValueError("--ic-fine must be >= --n")
    hf = LBOX / n_fine
    x = np.arange(n_fine) * hf
    xalt = x.copy()
    xalt[0] = LBOX
    m = n // 2
    y, yalt = x[None, :], xalt[None, :]
    Ch = np.empty((n_fine, m + 1), dtype=complex)
    for i0 in range(0, n_fine, block):
        xb, xab = x[i0:i0 + block, None], xalt[i0:i0 + block, None]
        g = 0.25 * (c0_expr(xb, y) + c0_expr(xab, y) + c0_expr(xb, yalt) + c0_expr(xab, yalt))
        Ch[i0:i0 + block] = np.fft.rfft(g, axis=1)[:, :m + 1]
    C = np.fft.fft(Ch, axis=0)
    Cn = np.zeros((n, m + 1), dtype=complex)
    Cn[:m] = C[:m]
    Cn[n - m + 1:] = C[n_fine - m + 1:]
    Cn[:, m] = 0.0
    return np.fft.irfft2(Cn * (n / n_fine) ** 2, s=(n, n))


def _pad_axis(C, n, axis):
    """Zero-pad the (unnormalised) DFT C along axis to length n >= N0, splitting Nyquist."""
    C = np.moveaxis(C, axis, 0)
    N0 = C.shape[0]
    out = np.zeros((n,) + C.shape[1:], dtype=complex)
    h = N0 // 2
    if n == N0:
        out[:] = C
    elif N0 % 2 == 0:
        out[:h] = C[:h]
        out[n - h + 1:] = C[h + 1:]
        out[h] = 0.5 * C[h]
        out[n - h] = 0.5 * C[h]
    else:
        out[:h + 1] = C[:h + 1]
        out[n - h:] = C[h + 1:]
    return np.moveaxis(out, 0, axis)


def initial_condition_resampled(n, n0, offset=0.0):
    """c0 sampled on the n0 x n0 grid, then Fourier-interpolated (trigonometric) to n x n."""
    c0 = initial_condition(n0, offset)
    if n0 == n:
        return c0
    if n0 > n:
        raise ValueError("--ic-n must not exceed --n")
    C = _pad_axis(_pad_axis(np.fft.fft2(c0), n, 0), n, 1)
    return np.real(np.fft.ifft2(C)) * (n / n0) ** 2


def f_bulk(c):
    return RHO * (c - CA) ** 2 * (CB - c) ** 2


def df_bulk(c):
    return 2.0 * RHO * (c - CA) * (CB - c) * (CA + CB - 2.0 * c)


def symbol_minus_laplacian(n, scheme):
    """K2 >= 0 on the rfft2 grid (axis 0: full, axis 1: half), the symbol of -lap."""
    h = LBOX / n
    kx = 2.0 * np.pi * np.fft.fftfreq(n, d=h)
    ky = 2.0 * np.pi * np.fft.rfftfreq(n, d=h)
    if scheme == "spectral":
        return kx[:, None] ** 2 + ky[None, :] ** 2
    if scheme == "fd5":
        return ((2.0 - 2.0 * np.cos(kx * h)) / h ** 2)[:, None] + \
               ((2.0 - 2.0 * np.cos(ky * h)) / h ** 2)[None, :]
    raise ValueError(scheme)


def half_spectrum_weights(n):
    """Multiplicity of each rfft2 column in the full spectrum (Parseval)."""
    w = np.full(n // 2 + 1, 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    return w[None, :]


def etdrk4_coefficients(Ldt, dt, m=32):
    """E, E2, Q, f1, f2, f3 of Kassam & Trefethen for the real (<= 0 or small) array L*dt."""
    r = np.exp(1j * np.pi * (np.arange(1, m + 1) - 0.5) / m)  # upper half circle; real parts
    Q = np.zeros_like(Ldt)
    f1 = np.zeros_like(Ldt)
    f2 = np.zeros_like(Ldt)
    f3 = np.zeros_like(Ldt)
    for rj in r:
        z = Ldt + rj
        ez = np.exp(z)
        z3 = z ** 3
        Q += ((np.exp(z / 2) - 1.0) / z).real
        f1 += ((-4.0 - z + ez * (4.0 - 3.0 * z + z * z)) / z3).real
        f2 += ((2.0 + z + ez * (z - 2.0)) / z3).real
        f3 += ((-4.0 - 3.0 * z - z * z + ez * (4.0 - z)) / z3).real
    return (np.exp(Ldt), np.exp(Ldt / 2), dt * Q / m, dt * f1 / m, dt * f2 / m, dt * f3 / m)


def schedule(times, dt_min, dt_rate, dt_max, dt_scale, piece_ratio=1.5):
    """List of (t_start, t_end, n_steps): constant dt in each piece, ends on every output time."""
    pieces = []
    t0 = 0.0
    for t1 in times:
        if t0 == 0.0:
            edges = [0.0, float(t1)]
        else:
            m = max(1, int(math.ceil(math.log(t1 / t0) / math.log(piece_ratio) - 1e-9)))
            edges = list(t0 * (t1 / t0) ** (np.arange(m + 1) / m))
            edges[0], edges[-1] = float(t0), float(t1)
        for a, b in zip(edges[:-1], edges[1:]):
            dt_target = min(dt_max, max(dt_min, dt_rate * a))
            n_base = max(1, int(math.ceil((b - a) / dt_target - 1e-9)))
            n_steps = max(1, int(math.ceil(n_base / dt_scale - 1e-9)))
            pieces.append((a, b, n_steps))
        t0 = float(t1)
    return pieces


def run_pieces(pieces, times, state, step, energy, finite, emit):
    """Steps state through the schedule (step(state, dt) -> new state) and emits a table row at
    t = 0 and at every output time. Returns the number of steps and the wall time."""
    F, mc, cmin, cmax = energy(state)
    emit(f"0 {F:.12g} {mc:.17g} {cmin:.6f} {cmax:.6f} 0 0 0")
    wall0 = time.perf_counter()
    steps = 0
    for a, b, nst in pieces:
        dt = (b - a) / nst
        for _ in range(nst):
            state = step(state, dt)
        steps += nst
        if not finite(state):
            emit(f"# blew up in piece [{a}, {b}] dt={dt}")
            sys.exit(1)
        if any(abs(b - t) < 1e-9 for t in times):
            F, mc, cmin, cmax = energy(state)
            emit(f"{b:g} {F:.12g} {mc:.17g} {cmin:.6f} {cmax:.6f} {dt:.6g} {steps} "
                 f"{time.perf_counter() - wall0:.1f}")
    return steps, time.perf_counter() - wall0


class Solver:
    def __init__(self, n, scheme, S):
        self.n = n
        self.h = LBOX / n
        self.S = S
        self.K2 = symbol_minus_laplacian(n, scheme)
        self.w = half_spectrum_weights(n)
        self.L = -MOB * self.K2 * (KAPPA * self.K2 + S)
        self.mK2 = -MOB * self.K2
        self.coef_cache = {}
        self.nfft = 0

    def to_real(self, chat):
        self.nfft += 1
        return np.fft.irfft2(chat, s=(self.n, self.n))

    def to_spec(self, c):
        self.nfft += 1
        return np.fft.rfft2(c)

    def nonlinear(self, chat):
        c = self.to_real(chat)
        return self.mK2 * (self.to_spec(df_bulk(c)) - self.S * chat)

    def coefficients(self, dt):
        key = float(dt)
        if key not in self.coef_cache:
            if len(self.coef_cache) > 4:
                self.coef_cache.clear()
            self.coef_cache[key] = etdrk4_coefficients(self.L * dt, dt)
        return self.coef_cache[key]

    def step(self, v, dt):
        E, E2, Q, f1, f2, f3 = self.coefficients(dt)
        Nv = self.nonlinear(v)
        a = E2 * v + Q * Nv
        Na = self.nonlinear(a)
        b = E2 * v + Q * Na
        Nb = self.nonlinear(b)
        c = E2 * a + Q * (2.0 * Nb - Nv)
        Nc = self.nonlinear(c)
        return E * v + Nv * f1 + 2.0 * (Na + Nb) * f2 + Nc * f3

    def sbdf2_step(self, v, v_old, N_old, dt, dt_old):
        """Variable-step SBDF2 (BDF2 on L, 2nd-order extrapolation of N); returns v_new, N(v)."""
        w = dt / dt_old
        Nv = self.nonlinear(v)
        rhs = (1.0 + w) * v - (w * w / (1.0 + w)) * v_old + dt * ((1.0 + w) * Nv - w * N_old)
        return rhs / ((1.0 + 2.0 * w) / (1.0 + w) - dt * self.L), Nv

    def energy(self, chat):
        c = self.to_real(chat)
        n2 = float(self.n) ** 2
        h2 = self.h ** 2
        bulk = h2 * np.sum(f_bulk(c))
        # rfft2 is unnormalised: sum_x |g|^2 = (1/n^2) sum_k |g_k|^2 (all n^2 modes; w counts the
        # conjugate half), so this is kappa/2 h^2 sum_x |grad c|^2 (spectral) or -kappa/2 h^2 c.L5c
        grad = 0.5 * KAPPA * (h2 / n2) * np.sum(self.w * self.K2 * np.abs(chat) ** 2)
        return bulk + grad, float(np.mean(c)), float(c.min()), float(c.max())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=512, help="grid points per side")
    ap.add_argument("--dt-scale", type=float, default=1.0, help="time step multiplier")
    ap.add_argument("--tmax", type=float, default=10000.0, help="last output time")
    ap.add_argument("--scheme", choices=["spectral", "fd5"], default="spectral")
    ap.add_argument("--S", type=float, default=1.0, help="linear stabilisation moved into L")
    ap.add_argument("--dt-min", type=float, default=0.0125, help="schedule: smallest dt")
    ap.add_argument("--dt-rate", type=float, default=0.00125, help="schedule: dt = rate * t ...")
    ap.add_argument("--dt-max", type=float, default=4.0, help="schedule: ... up to dt_max")
    ap.add_argument("--integrator", choices=["sbdf2", "etdrk4"], default="sbdf2")
    ap.add_argument("--ic-n", type=int, default=0,
                    help="sample c0 on this grid (default: --n) and Fourier-interpolate to --n")
    ap.add_argument("--ic-fine", type=int, default=0,
                    help="instead: project the continuum c0 (trapezoidal-rule Fourier coefficients "
                         "on this fine grid) on the --n grid's modes")
    ap.add_argument("--ic-offset", type=float, default=0.0,
                    help="sample c0 at (i + offset) h (0: the benchmark's x_i = i h; 0.5: cell centres)")
    ap.add_argument("--out", default=None, help="also write the table to this file")
    args = ap.parse_args()

    times = [t for t in OUT_TIMES if t <= args.tmax + 1e-12]
    pieces = schedule(times, args.dt_min, args.dt_rate, args.dt_max, args.dt_scale)
    solver = Solver(args.n, args.scheme, args.S)
    ic_n = args.ic_n if args.ic_n else args.n
    if args.ic_fine:
        chat = np.fft.rfft2(initial_condition_projected(args.n, args.ic_fine))
    else:
        chat = np.fft.rfft2(initial_condition_resampled(args.n, ic_n, args.ic_offset))

    lines = []

    def emit(s):
        print(s, flush=True)
        lines.append(s)

    emit(f"# pfhub1a_spectral.py scheme={args.scheme} n={args.n} h={LBOX / args.n:.6g} "
         f"dt_scale={args.dt_scale:g} S={args.S:g} dt_min={args.dt_min:g} "
         f"dt_rate={args.dt_rate:g} dt_max={args.dt_max:g} integrator={args.integrator} "
         f"ic_n={ic_n} ic_offset={args.ic_offset:g} ic_fine={args.ic_fine}")
    emit(f"# command: {' '.join(sys.argv)}")
    emit("# time energy mean_c min_c max_c dt_last steps wall_s")
    hist = {"v": None, "N": None, "dt": None}  # the last state, N(last state) and step

    def step(chat, dt):
        if args.integrator == "etdrk4" or hist["v"] is None:
            new = solver.step(chat, dt)
            if args.integrator == "sbdf2":
                hist["N"] = solver.nonlinear(chat)
        else:
            new, hist["N"] = solver.sbdf2_step(chat, hist["v"], hist["N"], dt, hist["dt"])
        hist["v"], hist["dt"] = chat, dt
        return new

    steps, wall = run_pieces(pieces, times, chat, step, solver.energy,
                             lambda c: np.all(np.isfinite(c[:4, :4])), emit)
    emit(f"# total steps {steps}, FFTs {solver.nfft}, wall {wall:.1f} s")
    if args.out:
        with open(args.out, "w") as fh:
            fh.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
