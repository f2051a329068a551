#!/usr/bin/python3
"""Reference solver for PFHub benchmark 1d: Cahn-Hilliard spinodal decomposition on a sphere.

What it solves
--------------
On the sphere S of radius r = 100 centred at the origin,

    F[c]   = int_S ( f(c) + kappa/2 |grad_S c|^2 ) dA,
    f(c)   = rho_s (c - c_alpha)^2 (c_beta - c)^2,   rho_s = 5, c_alpha = 0.3, c_beta = 0.7,
    dc/dt  = div_S ( M grad_S mu ),   mu = f'(c) - kappa Lap_S c,   M = 5, kappa = 2,
    c0     = 0.5 + 0.05 [ cos(8 th) cos(15 ph) + (cos(12 th) cos(10 ph))^2
                          + cos(2.5 th - 1.5 ph) cos(7 th - 2 ph) ],
    th = acos(z/r), ph = atan2(y, x)  (y = +0 on the cut, so ph = +pi there),

c0 interpolated at the mesh vertices.  Note that c0 is not smooth: the last term jumps across
the half-meridian y = 0, x < 0 (cos(2.5 th - 1.5 ph) is not 2 pi periodic in ph), and the
cos(15 ph) term makes the gradient grow like 1/sin(th) towards the poles.  The continuum F(0)
is therefore infinite; F(t) is finite for t > 0 but early times converge slowly with the mesh.

Discretisation
--------------
* Mesh: geodesic icosphere, level L = number of 1:4 subdivisions of the icosahedron (vertices
  projected to the sphere at every level): 10*4^L + 2 vertices (L = 4..7: 2562, 10242, 40962,
  163842).  Flat triangles; dolfin Mesh with tdim 2, gdim 3, cells oriented outward.
* Space: mixed P1 x P1 for (c, mu) (surface FEM, dolfin manifold gradients), consistent mass.
* Time: variable-step BDF2 (first step backward Euler); Newton on the coupled (c, mu) system.
  The linear operators (consistent mass M, stiffness K) are assembled once by dolfin; the
  nonlinear terms int f'(c_h) phi_i and int f''(c_h) phi_i phi_j are assembled in numpy with
  FIAT's degree-4 rule (exact here), checked against dolfin's assembly of the same forms at
  start-up and at every output (the printed "numpy" difference).  Each Newton system is
  solved by right-preconditioned GMRES (PETSc) with a lagged MUMPS LU of an earlier Jacobian
  as preconditioner, refactorised when GMRES needs more than --refactor-its iterations.
  Newton stops when the estimated remaining error (|d_k| rho/(1-rho), rho = |d_k|/|d_k-1|,
  max norm over c and mu) is below --newton-tol.  Mass int c dA is conserved to round-off.
* Step control: local error estimate err = max_nodes |c_{n+1} - c_pred|, c_pred the quadratic
  (linear on step 2) Lagrange extrapolation of the last accepted solutions; accept if
  err <= tol, new dt = dt * clip(0.9 (tol/err)^(1/3), 0.2, 2); dt <= dt_max; the step ratio is
  at most 2 (variable BDF2 zero-stability needs < 2.414); a Newton failure halves dt.  Steps
  are shortened (split in two, never in a tiny remainder) so that the output times
  1, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000 (up to --tmax) are hit exactly.
* Output: F = int f(c_h) dA (degree-4 quadrature, exact for the quartic of the P1 function)
  + kappa/2 int |grad c_h|^2 dA, and int c_h dA / area(mesh), at each output time.

How to run (one process; legacy FEniCS 2019 python3-dolfin with petsc4py)
-------------------------------------------------------------------------
    OMP_NUM_THREADS=1 /usr/bin/python3 tools/pfhub1d_fem.py --level 5 --tol 1e-2 --dt0 1e-4 --out l5.txt
    OMP_NUM_THREADS=1 /usr/bin/python3 tools/pfhub1d_fem.py --level 5 --tol 1.25e-3 --dt0 1e-4 --out l5_tight.txt

Options: --level, --tmax, --dt0, --dt-max, --tol (error tolerance), --out (F(t) table file,
rewritten at every output time, so a killed run keeps what it reached), and solver knobs.
The table has columns: time energy mean_c steps newton_its wall_s.
Speed: MUMPS runs on whatever libblas.so.3 is installed; Debian's default is the reference
BLAS, which makes the LU several times slower.  The reference runs used OpenBLAS for this
process only (LD_LIBRARY_PATH pointing at an unpacked libopenblas0-serial); results do not
depend on it beyond round-off.
"""
import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import dolfin as df
from petsc4py import PETSc

R = 100.0
RHO, CA, CB, KAPPA, MOB = 5.0, 0.3, 0.7, 2.0, 5.0
OUT_TIMES = [1, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000]


def icosphere(level, radius=R):
    """Vertices (n,3) and outward-oriented triangles (m,3) of a geodesic icosphere."""
    p = (1.0 + 5.0 ** 0.5) / 2.0
    v = np.array([[-1, p, 0], [1, p, 0], [-1, -p, 0], [1, -p, 0],
                  [0, -1, p], [0, 1, p], [0, -1, -p], [0, 1, -p],
                  [p, 0, -1], [p, 0, 1], [-p, 0, -1], [-p, 0, 1]], dtype=float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
                  [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
                  [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
                  [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    v /= np.linalg.norm(v, axis=1)[:, None]
    for _ in range(level):
        nv = v.shape[0]
        e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        e.sort(axis=1)
        ue, inv = np.unique(e, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        m = 0.5 * (v[ue[:, 0]] + v[ue[:, 1]])
        m /= np.linalg.norm(m, axis=1)[:, None]
        v = np.vstack([v, m])
        nf = f.shape[0]
        a = inv[:nf] + nv        # midpoint of edge (0,1)
        b = inv[nf:2 * nf] + nv  # (1,2)
        c = inv[2 * nf:] + nv    # (2,0)
        f = np.vstack([np.column_stack([f[:, 0], a, c]),
                       np.column_stack([f[:, 1], b, a]),
                       np.column_stack([f[:, 2], c, b]),
                       np.column_stack([a, b, c])])
    v *= radius
    # outward orientation
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    flip = np.einsum("ij,ij->i", n, v[f].mean(axis=1)) < 0
    f[flip] = f[flip][:, [0, 2, 1]]
    v[:, 1] += 0.0  # no -0.0 (atan2 branch)
    v[np.abs(v) < 1e-12 * radius] = 0.0
    return v, f


def dolfin_mesh(v, f):
    mesh = df.Mesh(df.MPI.comm_self)
    ed = df.MeshEditor()
    ed.open(mesh, "triangle", 2, 3)
    ed.init_vertices(v.shape[0])
    ed.init_cells(f.shape[0])
    for i, x in enumerate(v):
        ed.add_vertex(i, x)
    for i, t in enumerate(f):
        ed.add_cell(i, t)
    ed.close()
    mesh.init_cell_orientations(df.Expression(("x[0]", "x[1]", "x[2]"), degree=1))
    return mesh


def c_initial(x):
    th = np.arccos(np.clip(x[:, 2] / R, -1.0, 1.0))
    ph = np.arctan2(x[:, 1] + 0.0, x[:, 0])
    return 0.5 + 0.05 * (np.cos(8 * th) * np.cos(15 * ph)
                         + (np.cos(12 * th) * np.cos(10 * ph)) ** 2
                         + np.cos(2.5 * th - 1.5 * ph) * np.cos(7 * th - 2 * ph))


def csr_of(dolfin_matrix):
    ip, jj, vv = df.as_backend_type(dolfin_matrix).mat().getValuesCSR()
    return ip.astype(np.int64), jj.astype(np.int64), vv.copy()


class Problem:
    """Discrete operators of the P1 surface FEM on one icosphere level.

    The linear operators (consistent mass M, stiffness K) are assembled once by dolfin; the
    nonlinear terms int f'(c_h) phi_i and int f''(c_h) phi_i phi_j are assembled with numpy
    on the same elements with the same degree-4 quadrature rule (FIAT's, as FFC uses), which is
    exact for these polynomials.  check() compares them with dolfin's assembly of the forms.
    """

    def __init__(self, level):
        import FIAT
        v, f = icosphere(level)
        self.mesh = mesh = dolfin_mesh(v, f)
        self.V = V = df.FunctionSpace(mesh, "Lagrange", 1)
        self.n = n = V.dim()
        v2d = df.vertex_to_dof_map(V)
        self.cells = cells = v2d[mesh.cells()].astype(np.int64)
        X = V.tabulate_dof_coordinates().reshape(-1, 3)
        self.X = X
        e1 = X[cells[:, 1]] - X[cells[:, 0]]
        e2 = X[cells[:, 2]] - X[cells[:, 0]]
        self.area_e = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
        self.area = self.area_e.sum()
        qr = FIAT.create_quadrature(FIAT.ufc_simplex(2), 4)
        xy = np.asarray(qr.get_points())
        self.lam = np.column_stack([1.0 - xy[:, 0] - xy[:, 1], xy[:, 0], xy[:, 1]])  # (nq,3)
        self.wq = 2.0 * np.asarray(qr.get_weights())                                  # sum 1
        self.LL = np.einsum("qi,qj->qij", self.lam, self.lam).reshape(len(self.wq), 9)
        tr, te = df.TrialFunction(V), df.TestFunction(V)
        pM, jM, self.Md = csr_of(df.assemble(tr * te * df.dx))
        pK, jK, self.Kd = csr_of(df.assemble(df.inner(df.grad(tr), df.grad(te)) * df.dx))
        assert np.array_equal(pM, pK) and np.array_equal(jM, jK)
        import scipy.sparse as sp
        self.p, self.j, self.nnz = pM, jM, len(jM)
        self.M = sp.csr_matrix((self.Md, jM, pM), shape=(n, n))
        self.K = sp.csr_matrix((self.Kd, jM, pM), shape=(n, n))
        # position of every local (i, j) pair of every cell in the CSR data
        rows = np.repeat(np.arange(n), np.diff(pM))
        keys = rows * n + jM
        assert np.all(np.diff(keys) > 0)
        li = np.repeat(cells, 3, axis=1)            # (ne, 9): i index
        lj = np.tile(cells, (1, 3))                 # (ne, 9): j index
        self.pos = np.searchsorted(keys, (li * n + lj).ravel())
        assert np.array_equal(keys[self.pos], (li * n + lj).ravel())
        # block CSR (c rows then mu rows; c columns then mu columns)
        k = np.arange(self.nnz)
        rs, re = pM[rows], pM[rows + 1]
        self.pTL = rs + k
        self.pTR = re + k
        self.pBL = 2 * self.nnz + rs + k
        self.pBR = 2 * self.nnz + re + k
        self.bp = np.concatenate([2 * pM, 2 * self.nnz + 2 * pM[1:]]).astype(PETSc.IntType)
        bj = np.empty(4 * self.nnz, dtype=np.int64)
        bj[self.pTL] = jM; bj[self.pTR] = jM + n; bj[self.pBL] = jM; bj[self.pBR] = jM + n
        self.bj = bj.astype(PETSc.IntType)

    def cq(self, c):
        return c[self.cells] @ self.lam.T           # (ne, nq)

    def fprime_vec(self, c):
        cq = self.cq(c)
        g = dfun(cq) * self.wq * self.area_e[:, None]
        return np.bincount(self.cells.ravel(), weights=(g @ self.lam).ravel(), minlength=self.n)

    def fsecond_data(self, c):
        cq = self.cq(c)
        g = d2fun(cq) * self.wq * self.area_e[:, None]
        loc = (g @ self.LL).reshape(-1)
        return np.bincount(self.pos, weights=loc, minlength=self.nnz)

    def energy(self, c):
        bulk = (ffun(self.cq(c)) * self.wq).sum(axis=1) @ self.area_e
        return bulk + 0.5 * KAPPA * c @ (self.K @ c)

    def dolfin_energy(self, c):
        ch = df.Function(self.V)
        ch.vector()[:] = c
        dxq = df.dx(metadata={"quadrature_degree": 4})
        return df.assemble((RHO * (ch - CA) ** 2 * (CB - ch) ** 2
                            + 0.5 * KAPPA * df.inner(df.grad(ch), df.grad(ch))) * dxq)

    def check(self, c):
        """Compare the numpy nonlinear terms with dolfin's assembly of the same forms."""
        ch = df.Function(self.V)
        ch.vector()[:] = c
        te, tr = df.TestFunction(self.V), df.TrialFunction(self.V)
        dxq = df.dx(metadata={"quadrature_degree": 4})
        r = df.assemble(2 * RHO * (ch - CA) * (CB - ch) * (CB + CA - 2 * ch) * te * dxq).get_local()
        _, _, nd = csr_of(df.assemble(2 * RHO * ((CB - ch) ** 2 + (ch - CA) ** 2
                                                 - 4 * (ch - CA) * (CB - ch)) * tr * te * dxq))
        e1 = np.abs(r - self.fprime_vec(c)).max() / np.abs(r).max()
        e2 = np.abs(nd - self.fsecond_data(c)).max() / np.abs(nd).max()
        e3 = abs(self.energy(c) / self.dolfin_energy(c) - 1)
        return e1, e2, e3


def ffun(c):
    return RHO * (c - CA) ** 2 * (CB - c) ** 2


def dfun(c):
    return 2 * RHO * (c - CA) * (CB - c) * (CB + CA - 2 * c)


def d2fun(c):
    return 2 * RHO * ((CB - c) ** 2 + (c - CA) ** 2 - 4 * (c - CA) * (CB - c))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--level", type=int, default=5, help="icosphere level (4..7)")
    ap.add_argument("--tmax", type=float, default=1e4)
    ap.add_argument("--dt0", type=float, default=1e-4, help="first time step")
    ap.add_argument("--dt-max", type=float, default=50.0, help="largest time step")
    ap.add_argument("--tol", type=float, default=1e-2,
                    help="local error tolerance, max-norm of c - c_pred")
    ap.add_argument("--newton-tol", type=float, default=1e-7,
                    help="Newton stop: estimated remaining error (max norm of c and mu)")
    ap.add_argument("--newton-maxit", type=int, default=10)
    ap.add_argument("--lin-rtol", type=float, default=1e-6, help="GMRES relative tolerance")
    ap.add_argument("--refactor-its", type=int, default=10,
                    help="refactor the LU preconditioner when GMRES needed more iterations")
    ap.add_argument("--deadband", type=int, default=0,
                    help="1: keep dt unless the controller asks for < 0.85x or >= 1.25x (fewer "
                         "LU refactorisations); 0: change dt every step")
    ap.add_argument("--out", default=None, help="write the F(t) table to this file")
    ap.add_argument("--log-every", type=int, default=50, help="print every N steps")
    args = ap.parse_args()

    t_wall0 = time.time()
    df.set_log_level(df.LogLevel.WARNING)
    pb = Problem(args.level)
    n = pb.n
    M, K = pb.M, pb.K
    # initial condition and a consistent mu (only an initial guess: mu is algebraic)
    c = c_initial(pb.X)
    import scipy.sparse.linalg as spla
    mu, info = spla.cg(M, pb.fprime_vec(c) + KAPPA * (K @ c), rtol=1e-13, maxiter=1000) \
        if "rtol" in spla.cg.__code__.co_varnames else \
        spla.cg(M, pb.fprime_vec(c) + KAPPA * (K @ c), tol=1e-13, maxiter=1000)
    e_chk = pb.check(c)

    PETSc.Options().setValue("mat_mumps_icntl_7", 5)  # METIS ordering
    A = PETSc.Mat().createAIJ(size=(2 * n, 2 * n), csr=(pb.bp, pb.bj, np.zeros(4 * pb.nnz)),
                              comm=PETSc.COMM_SELF)
    P = PETSc.Mat().createAIJ(size=(2 * n, 2 * n), csr=(pb.bp, pb.bj, np.zeros(4 * pb.nnz)),
                              comm=PETSc.COMM_SELF)
    ksp = PETSc.KSP().create(PETSc.COMM_SELF)
    ksp.setType("gmres")
    ksp.setGMRESRestart(60)
    ksp.setPCSide(PETSc.PC.Side.RIGHT)
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType("mumps")
    ksp.setTolerances(rtol=args.lin_rtol, atol=1e-50, max_it=60)
    ksp.setFromOptions()
    bvec = PETSc.Vec().createSeq(2 * n, comm=PETSc.COMM_SELF)
    xvec = PETSc.Vec().createSeq(2 * n, comm=PETSc.COMM_SELF)
    stats = dict(newton=0, lin=0, fact=0)
    state = dict(refactor=True)

    def newton(u, hist_c, coef, idt):
        """Newton (GMRES with a lagged LU preconditioner) for the BDF step; u is updated."""
        a0, a1, a2 = coef
        cold = a1 * hist_c[-1] + (a2 * hist_c[-2] if a2 != 0.0 else 0.0)
        Mcold = M @ cold
        dprev = None
        for it in range(1, args.newton_maxit + 1):
            cc, mm = u[:n], u[n:]
            R = np.concatenate([idt * (a0 * (M @ cc) + Mcold) + MOB * (K @ mm),
                                M @ mm - pb.fprime_vec(cc) - KAPPA * (K @ cc)])
            data = np.empty(4 * pb.nnz)
            data[pb.pTL] = idt * a0 * pb.Md
            data[pb.pTR] = MOB * pb.Kd
            data[pb.pBL] = -KAPPA * pb.Kd - pb.fsecond_data(cc)
            data[pb.pBR] = pb.Md
            A.setValuesCSR(pb.bp, pb.bj, data); A.assemble()
            for attempt in range(2):
                if state["refactor"]:
                    P.setValuesCSR(pb.bp, pb.bj, data); P.assemble()
                    stats["fact"] += 1
                    fresh = True
                    state["refactor"] = False
                else:
                    fresh = False
                ksp.setOperators(A, P)
                bvec.setArray(R)
                ksp.solve(bvec, xvec)
                kits = ksp.getIterationNumber()
                stats["lin"] += kits
                if ksp.getConvergedReason() > 0:
                    break
                state["refactor"] = True
                if fresh:
                    break
            stats["newton"] += 1
            if ksp.getConvergedReason() <= 0:
                state["refactor"] = True
                return False, it
            if kits > args.refactor_its:
                state["refactor"] = True
            d = xvec.getArray().copy()
            if not np.all(np.isfinite(d)):
                return False, it
            u -= d
            dn = np.abs(d).max()
            if dn > 0.5:
                return False, it
            if dprev is not None:
                rho = dn / dprev
                if rho >= 1.0:
                    if it >= 3:
                        return False, it
                elif dn * rho / (1.0 - rho) < args.newton_tol:
                    return True, it
            if dn < 1e-3 * args.newton_tol:
                return True, it
            dprev = dn
        return False, args.newton_maxit

    out_times = [t for t in OUT_TIMES if t <= args.tmax * (1 + 1e-12)]
    if not out_times or out_times[-1] < args.tmax * (1 - 1e-12):
        out_times.append(args.tmax)

    u = np.concatenate([c, mu])
    hist_t, hist_u = [0.0], [u.copy()]
    t = 0.0
    dt_wish = args.dt0
    dt_prev = None
    nsteps = nrej = nfail = 0
    rows = []
    E0 = pb.dolfin_energy(c)
    M0 = (M @ c).sum()
    print("# level %d: %d vertices, %d cells, area %.6f (4 pi r^2 = %.6f), h in [%.4f, %.4f]"
          % (args.level, n, pb.mesh.num_cells(), pb.area, 4 * np.pi * R * R,
             pb.mesh.hmin(), pb.mesh.hmax()), flush=True)
    print("# numpy vs dolfin assembly, rel. max diff: f' %.1e, f'' %.1e, F %.1e"
          % e_chk, flush=True)
    print("# t=0: F=%.10e mean_c=%.12f  (setup %.1f s)" % (E0, M0 / pb.area, time.time() - t_wall0),
          flush=True)
    def summary():
        return ("steps %d rejected %d newton_fail %d newton_its %d gmres_its %d lu_factorisations %d "
                "wall_s %.1f" % (nsteps, nrej, nfail, stats["newton"], stats["lin"], stats["fact"],
                                 time.time() - t_wall0))

    def write_table():
        if not args.out:
            return
        with open(args.out + ".tmp", "w") as fh:
            fh.write("# pfhub1d_fem.py %s\n" % " ".join(sys.argv[1:]))
            fh.write("# level %d vertices %d cells %d area %.10f\n"
                     % (args.level, n, pb.mesh.num_cells(), pb.area))
            fh.write("# " + summary() + "\n")
            fh.write("# time energy mean_c steps newton_its wall_s\n")
            fh.write("%g %.10e %.12f %d %d %.1f\n" % (0.0, E0, M0 / pb.area, 0, 0, 0.0))
            for r in rows:
                fh.write("%g %.10e %.12f %d %d %.1f\n" % r)
        os.replace(args.out + ".tmp", args.out)

    iout = 0
    while iout < len(out_times):
        t_out = out_times[iout]
        dt_wish = min(dt_wish, args.dt_max)
        dt = dt_wish
        if dt_prev is not None:
            dt = min(dt, 2.0 * dt_prev)
        rem = t_out - t
        land = False
        if dt >= rem * (1 - 1e-10):
            dt, land = rem, True
        elif dt > 0.5 * rem:
            dt = 0.5 * rem
        if dt_prev is None:
            coef = (1.0, -1.0, 0.0)
        else:
            om = dt / dt_prev
            coef = ((1 + 2 * om) / (1 + om), -(1 + om), om * om / (1 + om))
        tn = t + dt
        k = min(len(hist_t), 3)
        ts = hist_t[-k:]
        upred = np.zeros_like(u)
        for i in range(k):
            wi = 1.0
            for j in range(k):
                if j != i:
                    wi *= (tn - ts[j]) / (ts[i] - ts[j])
            upred += wi * hist_u[-k + i]
        unew = upred.copy()
        ok, its = newton(unew, [h[:n] for h in hist_u], coef, 1.0 / dt)
        if not ok:
            nfail += 1
            dt_wish = 0.5 * dt
            if dt_wish < 1e-10:
                sys.exit("time step collapsed at t=%g" % t)
            continue
        err = np.abs(unew[:n] - upred[:n]).max() if k > 1 else 0.0
        if err > args.tol:
            nrej += 1
            dt_wish = dt * max(0.2, 0.9 * (args.tol / err) ** (1.0 / 3.0))
            continue
        nsteps += 1
        t = t_out if land else tn
        u = unew
        hist_t.append(t); hist_u.append(u.copy())
        if len(hist_t) > 3:
            hist_t.pop(0); hist_u.pop(0)
        dt_prev = dt
        fac = 2.0 if err == 0.0 else min(2.0, max(0.2, 0.9 * (args.tol / err) ** (1.0 / 3.0)))
        if args.deadband and 0.85 <= fac < 1.25:
            fac = 1.0  # keep dt: the lagged LU preconditioner stays good (see --deadband)
        if its > 5:
            fac = min(fac, 1.0)
        if dt < dt_wish * (1 - 1e-12) and fac >= 1.0:
            dt_wish = max(dt_wish, dt * fac)  # a shortened step says nothing against dt_wish
        else:
            dt_wish = dt * fac
        if nsteps % args.log_every == 0:
            print("  step %6d t=%.6g dt=%.4g err=%.2e newton=%d" % (nsteps, t, dt, err, its),
                  flush=True)
        if land:
            E = pb.dolfin_energy(u[:n])
            En = pb.energy(u[:n])
            mc = (M @ u[:n]).sum() / pb.area
            wall = time.time() - t_wall0
            rows.append((t, E, mc, nsteps, stats["newton"], wall))
            print("t=%-8g F=%.10e (numpy %.1e) mean_c=%.12f steps=%d rej=%d nfail=%d newton=%d "
                  "gmres=%d lu=%d wall=%.1fs" % (t, E, En / E - 1, mc, nsteps, nrej, nfail,
                                                 stats["newton"], stats["lin"], stats["fact"], wall),
                  flush=True)
            iout += 1
            write_table()
    wall = time.time() - t_wall0
    print("# done: " + summary(), flush=True)
    write_table()


if __name__ == "__main__":
    main()
