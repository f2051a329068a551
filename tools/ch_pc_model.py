#!/usr/bin/env python3
"""GMRES counts of two CH Newton preconditioners on an independent model (docs/theory.md 7.3).

A periodic n x n grid (spacing 48/n, five-point Laplacian L, K = -L, W = I) carries PFHub 1's
quartic (rho = 5, c in [0.3, 0.7], kappa = 2, M = 5). Three tanh discs are relaxed by backward
Euler with exact Newton to t = T, so the interfaces have their equilibrium profile. Then, for each
dt, J = I/dt - M L (D - kappa L) with D = V''(c) is solved for a random mean-free right-hand side
by right-preconditioned GMRES (no restart) to rtol 1e-2, with exact (LU) solves of each factor:

  local    P = shift (I - L S0)(I - S1 L), each particle's roots (spamguv's -comp_ch_pc factored)
  hessian  P = M (K + alpha I)(H + kappa alpha I), H = D + kappa K, alpha = sqrt(shift/(M kappa))
           (spamguv's -comp_ch_pc hessian)

    /usr/bin/python3 tools/ch_pc_model.py [n] [T] [discs]   # default 64 100 0; about 1 minute

discs > 0 puts that many discs of radius 5-8 at seeded random places (periodic), instead of the
three fixed ones, to see whether the counts grow with the number of domains.
"""
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

RHO, CA, CB, KAPPA, MOB = 5.0, 0.3, 0.7, 2.0, 5.0


def v1(c):
    return 2 * RHO * (c - CA) * (CB - c) * (CB + CA - 2 * c)


def v2(c):
    return 2 * RHO * ((CB - c) ** 2 - 4 * (c - CA) * (CB - c) + (c - CA) ** 2)


def gmres_count(a, pinv, b, rtol=1e-2, maxit=200):
    beta = np.linalg.norm(b)
    v = [b / beta]
    h = np.zeros((maxit + 1, maxit))
    for j in range(maxit):
        w = a @ pinv(v[j])
        for i in range(j + 1):
            h[i, j] = w @ v[i]
            w = w - h[i, j] * v[i]
        h[j + 1, j] = np.linalg.norm(w)
        e = np.zeros(j + 2)
        e[0] = beta
        y = np.linalg.lstsq(h[: j + 2, : j + 1], e, rcond=None)[0]
        if np.linalg.norm(h[: j + 2, : j + 1] @ y - e) < rtol * beta or h[j + 1, j] < 1e-14:
            return j + 1
        v.append(w / h[j + 1, j])
    return maxit


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 64
    t_relax = float(sys.argv[2]) if len(sys.argv) > 2 else 100.0
    discs = int(sys.argv[3]) if len(sys.argv) > 3 else 0
    hx = 48.0 / n
    t1 = sp.diags([1, 1, -2, 1, 1], [-n + 1, -1, 0, 1, n - 1], shape=(n, n))
    eye_n = sp.identity(n)
    lap = ((sp.kron(t1, eye_n) + sp.kron(eye_n, t1)) / hx**2).tocsc()
    k = -lap
    eye = sp.identity(n * n, format="csc")
    x = np.arange(n) * hx
    xx, yy = np.meshgrid(x, x, indexing="ij")
    width = np.sqrt(2 * KAPPA / RHO) / (CB - CA)

    def disc(cx, cy, r):
        return np.tanh((r - np.sqrt((xx - cx) ** 2 + (yy - cy) ** 2)) / width)

    if discs > 0:
        rng = np.random.default_rng(3)
        s = -np.ones((n, n))
        for _ in range(discs):
            cx, cy, r = rng.uniform(0, 48), rng.uniform(0, 48), rng.uniform(5, 8)
            dx = np.minimum(abs(xx - cx), 48 - abs(xx - cx))
            dy = np.minimum(abs(yy - cy), 48 - abs(yy - cy))
            s = np.maximum(s, np.tanh((r - np.sqrt(dx**2 + dy**2)) / width))
    else:
        s = np.maximum(disc(14, 14, 8), np.maximum(disc(34, 30, 10), disc(12, 36, 6)))
    c = (0.5 + 0.2 * s).ravel()
    t, dt = 0.0, 0.01
    while t < t_relax:  # backward Euler, exact Newton
        c0 = c.copy()
        for _ in range(20):
            f = (c - c0) / dt - MOB * (lap @ (v1(c) - KAPPA * (lap @ c)))
            jac = (eye / dt - MOB * lap @ (sp.diags(v2(c)) - KAPPA * lap)).tocsc()
            dc = sla.splu(jac).solve(f)
            c = c - dc
            if np.abs(dc).max() < 1e-10:
                break
        t += dt
        dt = min(dt * 1.5, t_relax / 20)
    d2 = v2(c)
    b = np.random.default_rng(1).standard_normal(n * n)
    b -= b.mean()

    def local(a):
        prod = MOB * KAPPA / a
        root = np.sqrt(prod)
        tot = np.maximum(2 * root, MOB * d2 / a)
        disc2 = tot * tot - 4 * prod
        s0 = np.where(disc2 <= 1e-12 * tot * tot, root, 0.5 * (tot + np.sqrt(np.maximum(disc2, 0))))
        s1 = prod / s0
        f0 = sla.splu((sp.diags(1 / s0) + k).tocsc()).solve
        f1 = sla.splu((sp.diags(1 / s1) + k).tocsc()).solve
        return lambda v: f1(f0(v) / s0 / s1) / a

    def hessian(a):
        alpha = np.sqrt(a / (MOB * KAPPA))
        f0 = sla.splu((k + alpha * eye).tocsc()).solve
        f1 = sla.splu((KAPPA * k + sp.diags(d2 + KAPPA * alpha)).tocsc()).solve
        return lambda v: f1(f0(v)) / MOB

    print(f"n = {n}, {discs or 3} discs, relaxed to t = {t_relax:g}: c in [{c.min():.4f}, {c.max():.4f}]")
    print("| dt | GMRES, local roots | GMRES, hessian |")
    print("|---|---|---|")
    for dt in [1e-3, 1e-2, 1e-1, 1, 3, 10, 30, 1e2, 3e2, 1e3, 1e4, 1e5]:
        a = 1 / dt
        jac = (a * eye - MOB * lap @ (sp.diags(d2) - KAPPA * lap)).tocsr()
        print(f"| {dt:g} | {gmres_count(jac, local(a), b)} | {gmres_count(jac, hessian(a), b)} |",
              flush=True)


if __name__ == "__main__":
    main()
