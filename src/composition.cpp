#include "spamguv/composition.hpp"

#include "spamguv/checks.hpp"
#include "spamguv/monitor.hpp"

#include <algorithm>
#include <cstring>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace spamguv {

static const std::vector<std::string> kDynamicsNames = {"ch", "lg"};
static const std::vector<std::string> kStatNames = {"feedback", "projection", "none"};
static const std::vector<std::string> kFormulationNames = {"auto", "implicit", "imex", "explicit"};

PetscErrorCode CompositionParams::SetFromOptions(MPI_Comm comm) {
  int d = (int)dynamics, s = (int)stat, f = (int)formulation;
  int pcv = (int)ch_pc, lf = sell_products ? 1 : 0;
  PetscBool dt_min_set = PETSC_FALSE;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Composition dynamics", "spamguv");
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_dynamics", "Dynamics: ch (Cahn-Hilliard, Eq 17) or lg (Landau-Ginzburg, Eq 14)",
                              kDynamicsNames, &d, nullptr));
  PetscCall(PetscOptionsReal("-comp_mobility", "CH mobility M* (Table 1) [um^4/us]", nullptr, mobility, &mobility, nullptr));
  PetscCall(PetscOptionsReal("-comp_gamma", "LG coefficient Gamma* (Table 1) [um^2/us]", nullptr, gamma, &gamma, nullptr));
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_stat",
                              "LG composition-stat: feedback (integral, Eq 41), projection (exact) or none", kStatNames, &s, nullptr));
  PetscCall(PetscOptionsReal("-comp_stat_gain", "Integral gain K of the composition-stat, dalpha/dt = K (<phi> - <phi>_0) [1/us^2]", nullptr,
                             stat_gain, &stat_gain, nullptr));
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_formulation",
                              "TS formulation: auto (from -ts_type), implicit, imex (stiff linear part implicit) or explicit",
                              kFormulationNames, &f, nullptr));
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_ch_pc",
                              "CH linear solves: factored (shift (I - L S0)(I - S1 L), ILU per factor, -ch_factor_large_ and "
                              "-ch_factor_small_ KSPs), mixed (exact (phi, mu) block solve, -mixed_ KSP) or assembled (-pc_type on the Jacobian)",
                              {"mixed", "factored", "assembled"}, &pcv, nullptr));
  PetscCall(PetscOptionsReal("-ch_factor_amg_above",
                             "A factor I - S L of the factored CH preconditioner gets one AMG V-cycle instead of ILU when "
                             "max s ||L||_inf is above this (0: always AMG; default inf: never) [-]",
                             nullptr, factor_amg_above, &factor_amg_above, nullptr));
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_lap_format",
                              "Format of L in the products of the residual and the matrix-free CH Jacobian: aij (the assembled CSR matrix) or "
                              "sell (a sliced-ELLPACK copy)",
                              {"aij", "sell"}, &lf, nullptr));
  PetscCall(PetscOptionsReal("-comp_newton_tol",
                             "Newton stops when its update is below this fraction of the TS error tolerance (weighted RMS "
                             "norm of -ts_rtol, -ts_atol); 0: -snes_* tolerances only [1]",
                             nullptr, newton_tol, &newton_tol, nullptr));
  {
    PetscBool b = clip_guess ? PETSC_TRUE : PETSC_FALSE;
    PetscCall(PetscOptionsBool("-comp_clip_guess",
                               "Newton's initial guess (the TS's predictor) is clipped to [min phi, max phi] of the last "
                               "accepted state",
                               nullptr, b, &b, nullptr));
    clip_guess = b;
    b = newton_max_norm ? PETSC_TRUE : PETSC_FALSE;
    PetscCall(PetscOptionsBool("-comp_newton_max_norm",
                               "-comp_newton_tol measures Newton's update by its largest weighted entry instead of the "
                               "weighted RMS norm",
                               nullptr, b, &b, nullptr));
    newton_max_norm = b;
    PetscCall(PetscOptionsReal("-comp_newton_bound",
                               "Newton's iterates stay within the range of the last accepted state widened by this fraction "
                               "of its width (at least 1) on either side; a stage whose last iterate was clipped has not "
                               "converged (negative: unbounded) [1]",
                               nullptr, newton_bound, &newton_bound, nullptr));
    PetscCall(PetscOptionsInt("-comp_newton_bound_its",
                              "A stage fails (and is retried with a smaller step) once this many of its Newton iterates were "
                              "clipped by -comp_newton_bound (0: only at -snes_max_it) [-]",
                              nullptr, newton_bound_its, &newton_bound_its, nullptr));
  }
  PetscCall(PetscOptionsReal("-comp_dt_min",
                             "The run stops with a reason when a step (other than the last) falls below this; default 1e-12 of -ts_max_time [us]",
                             nullptr, dt_min, &dt_min, &dt_min_set));
  PetscCall(PetscOptionsReal("-comp_imex_stab",
                             "IMEX splitting: the implicit part is the linearisation with V*'' = S (negative: S = max(0, max V*'') "
                             "of the initial state; 0: unstabilised) [-]",
                             nullptr, imex_stab, &imex_stab, nullptr));
  PetscCall(PetscOptionsReal("-comp_fault_nan_time", "Fault injection for tests: the right-hand side of particle 0 is NaN from this time on [us]",
                             nullptr, fault_nan_time, &fault_nan_time, nullptr));
  PetscOptionsEnd();
  if (dt_min_set) PetscCall(CheckRange(comm, "-comp_dt_min", dt_min, 0.0, INFINITY, true, false, "us"));
  ch_pc = (ChPreconditioner)pcv;
  sell_products = lf == 1;
  dynamics = (Dynamics)d;
  stat = (CompositionStat)s;
  formulation = (Formulation)f;
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckRange(comm, "-comp_mobility", mobility, 0.0, INFINITY, false, false, "um^4/us"));
  PetscCall(CheckRange(comm, "-comp_gamma", gamma, 0.0, INFINITY, false, false, "um^2/us"));
  PetscCall(CheckRange(comm, "-comp_stat_gain", stat_gain, 0.0, INFINITY, true, false, "1/us^2"));
  if (!(std::isinf(factor_amg_above) && factor_amg_above > 0)) // inf (the default): always ILU
    PetscCall(CheckRange(comm, "-ch_factor_amg_above", factor_amg_above, 0.0, INFINITY, true, true, "(or inf: always ILU)"));
  PetscCall(CheckRange(comm, "-comp_imex_stab", imex_stab, -INFINITY, INFINITY, false, false, "(negative: automatic)"));
  PetscCall(CheckRange(comm, "-comp_newton_tol", newton_tol, 0.0, 1.0, true, true, ""));
  PetscCall(CheckRange(comm, "-comp_newton_bound", newton_bound, -INFINITY, INFINITY, false, false, "(negative: unbounded)"));
  PetscCall(CheckIntRange(comm, "-comp_newton_bound_its", newton_bound_its, 0, 1000));
  if (!(std::isinf(fault_nan_time) && fault_nan_time > 0)) // inf (the default): no fault
    PetscCall(CheckRange(comm, "-comp_fault_nan_time", fault_nan_time, 0.0, INFINITY, true, false, "us (or inf: none)"));
  PetscFunctionReturn(0);
}

CompositionProblem::~CompositionProblem() {
  MatDestroy(&b_);
  MatDestroy(&jr_);
  MatDestroy(&jac_);
  MatDestroy(&shell_);
  VecDestroy(&newton_prev_);
  MatDestroy(&stiff_);
  MatDestroy(&lrc_);
  MatDestroy(&u_);
  MatDestroy(&v_);
  VecDestroy(&coupling_);
  VecDestroy(&work_);
  VecDestroy(&rw_);
  VecDestroy(&work2_);
  VecDestroy(&res_);
  VecDestroy(&res2_);
  MatDestroy(&mixed_);
  KSPDestroy(&mixed_ksp_);
  VecDestroy(&mixed_x_);
  VecDestroy(&d2v_);
  MatDestroy(&lap_sell_);
  VecDestroy(&mixed_b_);
}

// The (phi, mu) block system of a CH Newton step, rows 2i (phi) and 2i+1 (mu) of particle i:
//   shift dphi - M* L dmu = r,   dmu - B dphi = 0,
// whose Schur complement is J = shift I - M* L B: one sparse solve gives J^-1 r exactly, with
// blocks of L's stencil instead of the wider stencil of L B.
PetscErrorCode CompositionProblem::AssembleMixed() {
  PetscInt rstart, rend;
  PetscFunctionBeginUser;
  PetscCall(MatGetOwnershipRange(lap_, &rstart, &rend));
  if (!mixed_) {
    std::vector<PetscInt> dnz(2 * (rend - rstart)), onz(2 * (rend - rstart));
    for (PetscInt i = rstart; i < rend; ++i) {
      PetscInt nc;
      const PetscInt *cols;
      PetscCall(MatGetRow(lap_, i, &nc, &cols, nullptr));
      PetscInt d = 0;
      for (PetscInt k = 0; k < nc; ++k) d += cols[k] >= rstart && cols[k] < rend;
      dnz[2 * (i - rstart)] = d + 1; // L block plus the shift on the diagonal
      onz[2 * (i - rstart)] = nc - d;
      dnz[2 * (i - rstart) + 1] = d + 1; // B block plus the identity
      onz[2 * (i - rstart) + 1] = nc - d;
      PetscCall(MatRestoreRow(lap_, i, &nc, &cols, nullptr));
    }
    PetscCall(MatCreateAIJ(PetscObjectComm((PetscObject)lap_), 2 * (rend - rstart), 2 * (rend - rstart), 2 * n_, 2 * n_, 0, dnz.data(), 0,
                           onz.data(), &mixed_));
    PetscCall(MatCreateVecs(mixed_, &mixed_x_, &mixed_b_));
  }
  const PetscScalar *f2 = nullptr;
  PetscCall(VecGetArrayRead(d2v_, &f2)); // V*'' at the linearisation point (IMEX: S)
  std::vector<PetscInt> c2;
  std::vector<PetscScalar> v2;
  for (PetscInt i = rstart; i < rend; ++i) {
    PetscInt nc;
    const PetscInt *cols;
    const PetscScalar *vals;
    PetscCall(MatGetRow(lap_, i, &nc, &cols, &vals));
    c2.resize(nc + 1);
    v2.resize(nc + 1);
    const PetscInt rphi = 2 * i, rmu = 2 * i + 1;
    for (PetscInt k = 0; k < nc; ++k) {
      c2[k] = 2 * cols[k] + 1;
      v2[k] = -cp_.mobility * vals[k];
    }
    c2[nc] = rphi;
    v2[nc] = shift_;
    PetscCall(MatSetValues(mixed_, 1, &rphi, nc + 1, c2.data(), v2.data(), INSERT_VALUES));
    bool diag = false;
    for (PetscInt k = 0; k < nc; ++k) {
      c2[k] = 2 * cols[k];
      v2[k] = fe_.kappa * vals[k] - (cols[k] == i && f2 ? f2[i - rstart] : 0.0); // -B
      diag |= cols[k] == i;
    }
    PetscCheck(diag, PETSC_COMM_SELF, PETSC_ERR_PLIB, "Laplacian row without a diagonal entry");
    c2[nc] = rmu;
    v2[nc] = 1.0;
    PetscCall(MatSetValues(mixed_, 1, &rmu, nc + 1, c2.data(), v2.data(), INSERT_VALUES));
    PetscCall(MatRestoreRow(lap_, i, &nc, &cols, &vals));
  }
  if (f2) PetscCall(VecRestoreArrayRead(d2v_, &f2));
  PetscCall(MatAssemblyBegin(mixed_, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(mixed_, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChPcSetUp(PC pc) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  if (p->cp_.ch_pc == ChPreconditioner::Mixed) {
    PetscCall(p->AssembleMixed());
    PetscCall(p->SetUpMixedSolver(pc));
    PetscFunctionReturn(0);
  }
  PetscCall(p->factored_.Update(p->shift_, p->cp_.mobility, p->fe_.kappa, p->d2v_)); // IMEX: S
  PetscFunctionReturn(0);
}

// The mixed system's exact solve: LU, and in parallel LU of the whole system on every rank (at the
// N one rank handles in seconds MUMPS's parallel triangular solves cost more).
PetscErrorCode CompositionProblem::SetUpMixedSolver(PC pc) {
  PetscFunctionBeginUser;
  if (!mixed_ksp_) {
    PC ipc;
    PetscMPIInt size;
    PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)pc), &size));
    PetscCall(KSPCreate(PetscObjectComm((PetscObject)pc), &mixed_ksp_));
    PetscCall(KSPSetOptionsPrefix(mixed_ksp_, "mixed_"));
    PetscCall(KSPSetType(mixed_ksp_, KSPPREONLY));
    PetscCall(KSPGetPC(mixed_ksp_, &ipc));
    PetscCall(PCSetType(ipc, size > 1 ? PCREDUNDANT : PCLU));
    PetscCall(KSPSetFromOptions(mixed_ksp_));
  }
  PetscCall(KSPSetOperators(mixed_ksp_, mixed_, mixed_));
  PetscCall(KSPSetUp(mixed_ksp_));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChPcApply(PC pc, Vec x, Vec y) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  if (p->cp_.ch_pc != ChPreconditioner::Mixed) {
    PetscCall(p->factored_.Apply(x, y));
    PetscFunctionReturn(0);
  }
  const PetscScalar *in;
  PetscScalar *out;
  PetscInt nl;
  PetscCall(VecGetLocalSize(x, &nl));
  PetscCall(VecGetArrayRead(x, &in));
  PetscCall(VecGetArray(p->mixed_b_, &out));
  for (PetscInt i = 0; i < nl; ++i) {
    out[2 * i] = in[i];
    out[2 * i + 1] = 0.0;
  }
  PetscCall(VecRestoreArray(p->mixed_b_, &out));
  PetscCall(VecRestoreArrayRead(x, &in));
  PetscCall(KSPSolve(p->mixed_ksp_, p->mixed_b_, p->mixed_x_));
  PetscCall(VecGetArrayRead(p->mixed_x_, &in));
  PetscCall(VecGetArray(y, &out));
  for (PetscInt i = 0; i < nl; ++i) out[i] = in[2 * i];
  PetscCall(VecRestoreArray(y, &out));
  PetscCall(VecRestoreArrayRead(p->mixed_x_, &in));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::Setup(const SpamSurface &surface, Mat lap, Vec h, const FreeEnergyParams &fe,
                                         const CompositionParams &cp, double area) {
  PetscFunctionBeginUser;
  PetscCall(fe.Check(surface.particles().comm()));
  PetscCall(cp.Check(surface.particles().comm()));
  PetscCheck(fe.coupling == Coupling::None || h, surface.particles().comm(), PETSC_ERR_ARG_WRONGSTATE,
             "Curvature coupling needs the curvature field");
  surface_ = &surface;
  fe_ = fe;
  cp_ = cp;
  lap_ = lap;
  h_ = h;
  n_ = surface.particles().size();
  weight_ = area / n_;
  PetscCall(UseWeights(surface.lumped_areas()));
  PetscCall(MatCreateVecs(lap, &work_, &work2_));
  PetscCall(RefreshProducts());
  PetscCall(factored_.SetOperators(lap_, rw_));
  factored_.set_amg_above(cp_.factor_amg_above);
  PetscCall(VecDuplicate(work_, &coupling_));
  PetscCall(VecSet(coupling_, 0.0));
  PetscCall(FillCoupling()); // dC/dphi does not depend on phi: computed once per geometry
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::FillCoupling() {
  const PetscScalar *hh;
  PetscScalar *c;
  PetscInt nl;
  PetscFunctionBeginUser;
  if (!h_) PetscFunctionReturn(0);
  PetscCall(VecGetLocalSize(h_, &nl));
  PetscCall(VecGetArrayRead(h_, &hh));
  PetscCall(VecGetArray(coupling_, &c));
  for (PetscInt i = 0; i < nl; ++i) c[i] = fe_.dC(hh[i]);
  PetscCall(VecRestoreArray(coupling_, &c));
  PetscCall(VecRestoreArrayRead(h_, &hh));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::LocalTerms(Vec phi, Vec out, bool second) const {
  const PetscScalar *p, *c;
  PetscScalar *o;
  PetscInt nl;
  PetscFunctionBeginUser;
  PetscCall(VecGetLocalSize(phi, &nl));
  PetscCall(VecGetArrayRead(phi, &p));
  PetscCall(VecGetArrayRead(coupling_, &c));
  PetscCall(VecGetArray(out, &o));
  for (PetscInt i = 0; i < nl; ++i) o[i] = second ? fe_.d2V(p[i]) : fe_.dV(p[i]) + c[i];
  PetscCall(VecRestoreArray(out, &o));
  PetscCall(VecRestoreArrayRead(coupling_, &c));
  PetscCall(VecRestoreArrayRead(phi, &p));
  PetscFunctionReturn(0);
}

// The SELL copy of L for products (sliced ELLPACK: rows in slices of 8, padded to the slice's
// longest, so that the product vectorises over rows; measured 1.1-1.8x faster than CSR at
// N = 1e6, docs/performance.md), made again whenever L changes.
PetscErrorCode CompositionProblem::RefreshProducts() {
  PetscFunctionBeginUser;
  PetscCall(MatDestroy(&lap_sell_));
  if (cp_.sell_products) PetscCall(MatConvert(lap_, MATSELL, MAT_INITIAL_MATRIX, &lap_sell_));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChemicalPotential(Vec phi, Vec mu) const {
  PetscFunctionBeginUser;
  PetscCall(LocalTerms(phi, work2_, false));
  PetscCall(MatMult(Products(), phi, mu));
  PetscCall(VecAYPX(mu, -fe_.kappa, work2_)); // mu = -kappa L phi + V*' + dC
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::RightHandSide(Vec phi, Vec r) const {
  PetscFunctionBeginUser;
  PetscCall(ChemicalPotential(phi, work_));
  if (cp_.dynamics == Dynamics::CahnHilliard) {
    PetscCall(MatMult(Products(), work_, r));
    PetscCall(VecScale(r, cp_.mobility));
  } else {
    PetscCall(VecCopy(work_, r));
    PetscCall(VecScale(r, -cp_.gamma));
    if (cp_.stat == CompositionStat::Feedback) PetscCall(VecShift(r, -alpha_));
    if (cp_.stat == CompositionStat::Projection) {
      PetscScalar s;
      PetscCall(WeightedSum(r, &s));
      PetscCall(VecShift(r, -s / total_weight_));
    }
  }
  PetscFunctionReturn(0);
}

// dR/dphi: CH M* L B, LG -Gamma* B, with B = diag(V*'') - kappa L (the projection's rank-one part
// is added by the callers).
PetscErrorCode CompositionProblem::Linearisation(Vec phi, Mat *j) {
  PetscFunctionBeginUser;
  if (!b_) PetscCall(MatDuplicate(lap_, MAT_COPY_VALUES, &b_));
  else PetscCall(MatCopy(lap_, b_, SAME_NONZERO_PATTERN));
  PetscCall(MatScale(b_, -fe_.kappa));
  if (!d2v_) PetscCall(VecDuplicate(work_, &d2v_));
  PetscCall(LocalTerms(phi, d2v_, true));
  PetscCall(MatDiagonalSet(b_, d2v_, ADD_VALUES));
  if (cp_.dynamics == Dynamics::CahnHilliard) {
    PetscCall(MatMatMult(lap_, b_, jr_ ? MAT_REUSE_MATRIX : MAT_INITIAL_MATRIX, PETSC_DEFAULT, &jr_));
    PetscCall(MatScale(jr_, cp_.mobility));
  } else {
    if (!jr_) PetscCall(MatDuplicate(b_, MAT_COPY_VALUES, &jr_));
    else PetscCall(MatCopy(b_, jr_, SAME_NONZERO_PATTERN));
    PetscCall(MatScale(jr_, -cp_.gamma));
  }
  *j = jr_;
  PetscFunctionReturn(0);
}

// The stiff linear part K of R (IMEX): CH -M* kappa L^2, LG Gamma* kappa L.
// The implicit part of the IMEX splitting: the equation's linearisation with V*'' replaced by the
// constant S, CH M* L (S - kappa L), LG -Gamma* (S - kappa L). With S at least half the largest
// V*'' of the state the explicit remainder M* L (V*'(phi) - S phi) no longer limits the step
// (the stabilised semi-implicit scheme of Shen and Yang; docs/theory.md 7.3).
PetscErrorCode CompositionProblem::ScaleStiff() {
  PetscFunctionBeginUser;
  if (cp_.dynamics == Dynamics::CahnHilliard) {
    PetscCall(MatScale(stiff_, -cp_.mobility * fe_.kappa)); // -M* kappa L^2
    if (stab_ != 0.0) PetscCall(MatAXPY(stiff_, cp_.mobility * stab_, lap_, SUBSET_NONZERO_PATTERN));
  } else {
    PetscCall(MatScale(stiff_, cp_.gamma * fe_.kappa)); // Gamma* kappa L
    if (stab_ != 0.0) PetscCall(MatShift(stiff_, -cp_.gamma * stab_));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::StiffMatrix(Mat *k) {
  PetscFunctionBeginUser;
  if (!stiff_) {
    if (cp_.dynamics == Dynamics::CahnHilliard) PetscCall(MatMatMult(lap_, lap_, MAT_INITIAL_MATRIX, PETSC_DEFAULT, &stiff_));
    else PetscCall(MatDuplicate(lap_, MAT_COPY_VALUES, &stiff_));
    PetscCall(ScaleStiff());
  }
  *k = stiff_;
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ExplicitPart(Vec phi, Vec r) const {
  PetscFunctionBeginUser;
  PetscCall(RightHandSide(phi, r));
  PetscCall(MatMult(stiff_, phi, work_));
  PetscCall(VecAXPY(r, -1.0, work_));
  PetscFunctionReturn(0);
}

// The exact projection makes dR/dphi = -Gamma* (B - 1 (1^T B) / N): a sparse part (pmat) plus a
// rank-one term, applied matrix-free through MATLRC; the preconditioner sees the sparse part.
PetscErrorCode CompositionProblem::ProjectionCorrection(Mat pmat, Mat *amat) {
  PetscFunctionBeginUser;
  if (!lrc_) {
    PetscInt nl;
    PetscCall(MatGetLocalSize(pmat, &nl, nullptr));
    PetscCall(MatCreateDense(PetscObjectComm((PetscObject)pmat), nl, PETSC_DECIDE, n_, 1, nullptr, &u_));
    PetscCall(MatDuplicate(u_, MAT_DO_NOT_COPY_VALUES, &v_));
    PetscCall(MatCreateLRC(pmat, u_, nullptr, v_, &lrc_));
  }
  Vec ucol, vcol;
  PetscCall(MatDenseGetColumnVecWrite(u_, 0, &ucol));
  PetscCall(VecSet(ucol, -cp_.gamma / total_weight_)); // the Jacobian's term -(Gamma*/sum W) 1 (B^T W 1)^T
  PetscCall(MatDenseRestoreColumnVecWrite(u_, 0, &ucol));
  PetscCall(MatDenseGetColumnVecWrite(v_, 0, &vcol));
  if (rw_) PetscCall(VecCopy(rw_, work_));
  else PetscCall(VecSet(work_, 1.0));
  PetscCall(MatMultTranspose(b_, work_, vcol));
  PetscCall(MatDenseRestoreColumnVecWrite(v_, 0, &vcol));
  PetscCall(MatAssemblyBegin(lrc_, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(lrc_, MAT_FINAL_ASSEMBLY));
  *amat = lrc_;
  PetscFunctionReturn(0);
}

// out = shift I - x, on x's nonzero pattern (the IJacobian of F = udot - x u)
static PetscErrorCode ShiftMinus(Mat x, PetscReal shift, Mat out) {
  PetscFunctionBeginUser;
  PetscCall(MatCopy(x, out, SAME_NONZERO_PATTERN));
  PetscCall(MatScale(out, -1.0));
  PetscCall(MatShift(out, shift));
  PetscFunctionReturn(0);
}

std::string CompositionProblem::StopReason(TS ts) const { return floor_note_.empty() ? DivergenceAdvice(ts) : floor_note_; }

// Before every stage, retries included: a step below -comp_dt_min (unless it is the last one,
// which meets the end time) stops the run with the reason, instead of crawling on ever smaller
// steps towards a time the solver cannot pass.
PetscErrorCode CompositionProblem::StepFloor(TS ts, PetscReal) {
  CompositionProblem *p;
  PetscReal t, dt, tmax;
  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &p));
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetMaxTime(ts, &tmax));
  if (dt < p->dt_floor_ && t + dt < tmax - p->dt_floor_ && p->floor_note_.empty()) {
    char note[512];
    std::snprintf(note, sizeof(note), "TS stopped: the step fell to %.3g us at t = %.10g us, below -comp_dt_min = %.3g us, so the "
                  "solver cannot pass this time (every larger step was rejected: a non-finite or singular state?). Remedy: check the "
                  "last outputs and the monitor file; a smaller -comp_dt_min only allows smaller steps",
                  (double)dt, (double)t, p->dt_floor_);
    p->floor_note_ = note;
    PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_STEP_REJECTED));
  }
  PetscFunctionReturn(0);
}

// -comp_fault_nan_time: from that time on, the right-hand side of particle 0 is NaN (a fault
// injected to test how a run detects and stops on non-finite values)
PetscErrorCode CompositionProblem::InjectFault(PetscReal t, Vec r) const {
  PetscFunctionBeginUser;
  if (t >= cp_.fault_nan_time) {
    PetscInt lo;
    PetscCall(VecGetOwnershipRange(r, &lo, nullptr));
    if (lo == 0) PetscCall(VecSetValue(r, 0, NAN, INSERT_VALUES));
    PetscCall(VecAssemblyBegin(r));
    PetscCall(VecAssemblyEnd(r));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::IFunctionImplicit(TS, PetscReal t, Vec u, Vec udot, Vec f, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(p->RightHandSide(u, f));
  PetscCall(p->InjectFault(t, f));
  PetscCall(VecAYPX(f, -1.0, udot)); // F = udot - R(u)
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChJacobianMult(Mat a, Vec x, Vec y) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(a, &p));
  PetscCall(MatMult(p->Products(), x, p->work_));
  PetscCall(VecScale(p->work_, -p->fe_.kappa));
  PetscCall(VecPointwiseMult(p->work2_, p->d2v_, x));
  PetscCall(VecAXPY(p->work_, 1.0, p->work2_)); // B x
  PetscCall(MatMult(p->Products(), p->work_, y));
  PetscCall(VecAXPBY(y, p->shift_, -p->cp_.mobility, x));
  PetscFunctionReturn(0);
}

PetscErrorCode ClipToRange(Vec x, PetscReal lo, PetscReal hi, bool keep_sum, PetscInt *count, Vec weights) {
  PetscScalar *a;
  const PetscScalar *w = nullptr;
  PetscInt nl, local = 0, n;
  double removed[2] = {0.0, 0.0}, total[2];
  PetscFunctionBeginUser;
  PetscCall(VecGetLocalSize(x, &nl));
  PetscCall(VecGetSize(x, &n));
  PetscCall(VecGetArray(x, &a));
  if (weights) PetscCall(VecGetArrayRead(weights, &w));
  for (PetscInt i = 0; i < nl; ++i) {
    const PetscReal v = PetscRealPart(a[i]), wi = w ? PetscRealPart(w[i]) : 1.0;
    removed[1] += wi;
    if (v < lo || v > hi) {
      a[i] = std::min(std::max(v, lo), hi);
      removed[0] += wi * (v - PetscRealPart(a[i]));
      ++local;
    }
  }
  if (weights) PetscCall(VecRestoreArrayRead(weights, &w));
  PetscCall(VecRestoreArray(x, &a));
  const MPI_Comm comm = PetscObjectComm((PetscObject)x);
  PetscCallMPI(MPIU_Allreduce(&local, count, 1, MPIU_INT, MPI_SUM, comm));
  PetscCallMPI(MPIU_Allreduce(removed, total, 2, MPI_DOUBLE, MPI_SUM, comm));
  if (*count && keep_sum) PetscCall(VecShift(x, weights ? total[0] / total[1] : total[0] / n));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::StateRange(PetscReal *lo, PetscReal *hi) const {
  Vec u;
  PetscFunctionBeginUser;
  PetscCall(TSGetSolution(ts_, &u));
  PetscCall(VecMin(u, nullptr, lo));
  PetscCall(VecMax(u, nullptr, hi));
  PetscFunctionReturn(0);
}

// The BDF predictor extrapolates each particle's phi through the last order + 1 states. Where an
// interface crossed a particle in those steps, the extrapolated value lies far outside the wells
// (up to 3 |phi| for BDF2 at equal steps), and through the cubic V*' the first residual is then
// 1e4-1e9 times that of the previous state's guess: at N = 1e6 Newton then diverged from it at
// dt ~ 2-8 us. Values inside the range of the last accepted state are kept.
PetscErrorCode CompositionProblem::ClipGuess(SNES, Vec x, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  Vec u;
  PetscReal lo, hi;
  PetscInt count;
  PetscFunctionBeginUser;
  PetscCall(TSGetSolution(p->ts_, &u));
  if (u == x) PetscFunctionReturn(0);
  PetscCall(p->StateRange(&lo, &hi));
  PetscCall(ClipToRange(x, lo, hi, p->cp_.dynamics == Dynamics::CahnHilliard, &count, p->rw_));
  p->clipped_ += count;
  if (count) PetscCall(PetscInfo(p->ts_, "Newton's initial guess clipped to [%g, %g] at %" PetscInt_FMT " particles\n", (double)lo, (double)hi, count));
  PetscFunctionReturn(0);
}

// After each Newton update: for CH the iterate's sum is set to that of the last accepted state,
// which every stage must keep. GMRES keeps the mean of its right-hand side only as well as its
// residual polynomial treats the mean mode, and a sum error of round-off size can then grow from
// one Newton iteration to the next: on the shortened last step of smooth-static-ch it grew
// twelvefold per iteration, to 5.7e-8 (2.9e-11 of sum |phi0|).
// With newton_bound >= 0 the iterate is also kept within the range of the last accepted state
// widened by newton_bound of its width (at least 1) on either side. Far outside the wells the
// cubic V*' makes Newton crawl back by 2/3 per iteration; at N = 1e6 single particles were left
// at phi = -4 when the RMS test stopped. A stage whose last iterate was clipped has not converged.
PetscErrorCode CompositionProblem::NewtonPostCheck(SNESLineSearch, Vec, Vec, Vec w, PetscBool *, PetscBool *changed_w, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  p->newton_clipped_ = false;
  const bool ch = p->cp_.dynamics == Dynamics::CahnHilliard;
  if (p->cp_.newton_bound >= 0) {
    PetscReal lo, hi;
    PetscInt count;
    PetscCall(p->StateRange(&lo, &hi));
    // a width below 1 (a state still close to uniform, as at the start of spinodal decomposition)
    // counts as 1, so that phi can leave it as fast as the dynamics need
    const PetscReal m = p->cp_.newton_bound * std::max(hi - lo, (PetscReal)1.0);
    PetscCall(ClipToRange(w, lo - m, hi + m, false, &count)); // for CH the sum is set below
    p->newton_clipped_ = count > 0;
    p->iterate_clipped_ += count;
    if (count) {
      *changed_w = PETSC_TRUE;
      PetscCall(PetscInfo(p->ts_, "Newton iterate clipped to [%g, %g] at %" PetscInt_FMT " particles\n", (double)(lo - m), (double)(hi + m), count));
    }
  }
  if (ch) {
    Vec u;
    PetscScalar su, sw;
    PetscCall(TSGetSolution(p->ts_, &u));
    PetscCall(p->WeightedSum(u, &su));
    PetscCall(p->WeightedSum(w, &sw));
    PetscCall(VecShift(w, (su - sw) / p->total_weight_));
    *changed_w = PETSC_TRUE;
  }
  PetscFunctionReturn(0);
}

// The update x_k - x_{k-1} of Newton's last iteration, in the TS's weighted RMS norm (or its
// largest weighted entry, -comp_newton_max_norm), is an estimate of the error left in the stage:
// below newton_tol of the error tolerance it cannot spoil the step's error estimate (the
// criterion of the BDF codes of Hindmarsh and Brown). After an iterate was clipped
// (NewtonPostCheck) the stage has not converged, however small the update.
PetscErrorCode CompositionProblem::NewtonConverged(SNES snes, PetscInt it, PetscReal xnorm, PetscReal snorm, PetscReal fnorm,
                                                   SNESConvergedReason *reason, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  Vec x;
  PetscFunctionBeginUser;
  PetscCall(SNESConvergedDefault(snes, it, xnorm, snorm, fnorm, reason, nullptr));
  PetscCall(SNESGetSolution(snes, &x));
  if (!p->newton_prev_) PetscCall(VecDuplicate(x, &p->newton_prev_));
  if (it == 0) p->clipped_its_ = 0;
  else if (p->newton_clipped_) ++p->clipped_its_;
  if (it > 0 && *reason == SNES_CONVERGED_ITERATING) {
    PetscReal wrms, wa, wr;
    PetscCall(TSErrorWeightedNorm(p->ts_, x, p->newton_prev_, p->cp_.newton_max_norm ? NORM_INFINITY : NORM_2, &wrms, &wa, &wr));
    if (wrms < p->cp_.newton_tol && !p->newton_clipped_) *reason = SNES_CONVERGED_SNORM_RELATIVE;
    else if (p->cp_.newton_bound_its > 0 && p->clipped_its_ >= p->cp_.newton_bound_its) {
      // Newton came back to the bound: at N = 1e6 such stages cycled, the same few particles
      // clipped every sixth iteration, ||F|| jumping 600-fold each time, until -snes_max_it
      *reason = SNES_DIVERGED_FUNCTION_DOMAIN;
      ++p->bound_failures_;
      PetscCall(PetscInfo(snes, "%d Newton iterates clipped by -comp_newton_bound: the stage fails\n", p->clipped_its_));
    }
  }
  PetscCall(VecCopy(x, p->newton_prev_));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::IJacobianImplicit(TS, PetscReal, Vec u, Vec, PetscReal shift, Mat a, Mat pmat,
                                                     void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  Mat jr;
  PetscFunctionBeginUser;
  p->shift_ = shift;
  if (p->shell_) { // only V*'' at u is needed; the assembly marks the operator as changed
    PetscCall(p->LocalTerms(u, p->d2v_, true));
    PetscCall(MatAssemblyBegin(pmat, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(pmat, MAT_FINAL_ASSEMBLY));
    PetscFunctionReturn(0);
  }
  PetscCall(p->Linearisation(u, &jr));
  PetscCall(ShiftMinus(jr, shift, pmat));
  if (p->cp_.dynamics == Dynamics::LandauGinzburg && p->cp_.stat == CompositionStat::Projection) {
    Mat lrc;
    PetscCall(p->ProjectionCorrection(pmat, &lrc));
  } else if (a != pmat) {
    PetscCall(MatAssemblyBegin(a, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(a, MAT_FINAL_ASSEMBLY));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::IFunctionImex(TS, PetscReal, Vec u, Vec udot, Vec f, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(MatMult(p->stiff_, u, f));
  PetscCall(VecAYPX(f, -1.0, udot)); // F = udot - K u
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::IJacobianImex(TS, PetscReal, Vec, Vec, PetscReal shift, Mat, Mat pmat, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  p->shift_ = shift;
  PetscCall(ShiftMinus(p->stiff_, shift, pmat));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::RHSFunctionImex(TS, PetscReal t, Vec u, Vec g, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(p->ExplicitPart(u, g));
  PetscCall(p->InjectFault(t, g));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::RHSFunctionFull(TS, PetscReal t, Vec u, Vec g, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(p->RightHandSide(u, g));
  PetscCall(p->InjectFault(t, g));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::RHSJacobianFull(TS, PetscReal, Vec u, Mat, Mat pmat, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  Mat jr;
  PetscFunctionBeginUser;
  PetscCall(p->Linearisation(u, &jr));
  PetscCall(MatCopy(jr, pmat, SAME_NONZERO_PATTERN));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::PostStep(TS ts) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &p));
  if (p->cp_.dynamics == Dynamics::LandauGinzburg && p->cp_.stat == CompositionStat::Feedback) {
    PetscReal t, t0;
    Vec u;
    double total = 0.0;
    PetscCall(TSGetTime(ts, &t));
    PetscCall(TSGetPrevTime(ts, &t0));
    PetscCall(TSGetSolution(ts, &u));
    PetscCall(p->TotalComposition(u, &total));
    p->alpha_ += p->cp_.stat_gain * (t - t0) * (total / p->total_weight_ - p->mean0_); // integral feedback (Eq 41)
  }
  PetscFunctionReturn(0);
}

// A stage with Inf or NaN (a failed linear solve, an explicit scheme past its limit) is outside the
// domain: TSAdapt rejects the step and retries with a smaller one instead of propagating it.
PetscErrorCode CompositionProblem::FiniteStage(TS, PetscReal, Vec y, PetscBool *accept) {
  PetscReal norm;
  PetscFunctionBeginUser;
  PetscCall(VecNorm(y, NORM_INFINITY, &norm));
  *accept = PetscIsInfOrNanReal(norm) ? PETSC_FALSE : PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::TotalComposition(Vec phi, double *total) const {
  PetscScalar s;
  PetscFunctionBeginUser;
  PetscCall(WeightedSum(phi, &s));
  *total = PetscRealPart(s);
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::WeightedSum(Vec x, PetscScalar *s) const {
  PetscFunctionBeginUser;
  PetscCall(spamguv::WeightedSum(x, rw_, s));
  PetscFunctionReturn(0);
}

// Particle weights W_i = weight_ rw_i with rw_ of mean 1 (nullptr: uniform, rw_i = 1), so that the
// sums of the uniform case stay as they were.
PetscErrorCode CompositionProblem::UseWeights(Vec areas) {
  PetscFunctionBeginUser;
  PetscCall(VecDestroy(&rw_));
  total_weight_ = (double)n_;
  if (!areas) PetscFunctionReturn(0);
  PetscScalar sum;
  PetscCall(VecDuplicate(areas, &rw_));
  PetscCall(VecCopy(areas, rw_));
  PetscCall(VecSum(rw_, &sum));
  weight_ = PetscRealPart(sum) / n_;
  PetscCall(VecScale(rw_, 1.0 / weight_));
  PetscCall(VecSum(rw_, &sum));
  total_weight_ = PetscRealPart(sum);
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::Energy(Vec phi, FreeEnergy *e) const {
  const PetscScalar *p, *lp, *hh = nullptr;
  PetscInt nl;
  double loc[4] = {0, 0, 0, 0}, glob[4];
  PetscFunctionBeginUser;
  PetscCall(MatMult(lap_, phi, work_));
  PetscCall(VecGetLocalSize(phi, &nl));
  PetscCall(VecGetArrayRead(phi, &p));
  PetscCall(VecGetArrayRead(work_, &lp));
  if (h_) PetscCall(VecGetArrayRead(h_, &hh));
  const PetscScalar *rw = nullptr;
  if (rw_) PetscCall(VecGetArrayRead(rw_, &rw));
  for (PetscInt i = 0; i < nl; ++i) {
    const double r = rw ? PetscRealPart(rw[i]) : 1.0;
    loc[0] += -0.5 * fe_.kappa * r * p[i] * lp[i];
    loc[1] += r * fe_.V(p[i]);
    loc[2] += hh ? r * fe_.C(p[i], hh[i]) : 0.0;
  }
  if (rw_) PetscCall(VecRestoreArrayRead(rw_, &rw));
  if (h_) PetscCall(VecRestoreArrayRead(h_, &hh));
  PetscCall(VecRestoreArrayRead(work_, &lp));
  PetscCall(VecRestoreArrayRead(phi, &p));
  PetscCallMPI(MPIU_Allreduce(loc, glob, 3, MPI_DOUBLE, MPI_SUM, PetscObjectComm((PetscObject)phi)));
  e->mixing = weight_ * glob[0];
  e->demixing = weight_ * glob[1];
  e->coupling = weight_ * glob[2];
  e->seed_eq46 = (2.0 * glob[0] / fe_.kappa + glob[1] + glob[2]); // sum_j (|grad phi_j|^2 + V*_j + C_j)
  PetscFunctionReturn(0);
}

static bool IsExplicitType(TSType t) {
  for (const char *e : {TSEULER, TSRK, TSSSP, TSMPRK})
    if (!std::strcmp(t, e)) return true;
  return false;
}

// Types whose Newton unknown is a state of phi (a step or stage value): ClipGuess and
// NewtonPostCheck apply there. Not to rosw (stage increments) or irk (all stages in one vector).
static bool SolvesForStates(TSType t) {
  for (const char *e : {TSBDF, TSBEULER, TSCN, TSTHETA, TSARKIMEX})
    if (!std::strcmp(t, e)) return true;
  return false;
}

PetscErrorCode CompositionProblem::AttachFunctions(TS ts, Vec phi) {
  TSType type;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  Mat jr;
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);
  KSP ksp;
  {
    SNES snes;
    PetscCall(TSGetSNES(ts, &snes));
    PetscCall(SNESGetKSP(snes, &ksp));
  }
  if (!res_) PetscCall(VecDuplicate(phi, &res_));
  if (!res2_) PetscCall(VecDuplicate(phi, &res2_));
  if (!d2v_) PetscCall(VecDuplicate(work_, &d2v_));
  switch (used_) {
  case Formulation::Implicit: {
    if (cp_.dynamics == Dynamics::CahnHilliard && cp_.ch_pc != ChPreconditioner::Assembled) {
      // the shell preconditioners never look at the assembled Jacobian (with L B's wider stencil)
      PetscInt nl;
      PetscCall(VecGetLocalSize(phi, &nl));
      if (!shell_) {
        PetscCall(MatCreateShell(comm, nl, nl, n_, n_, this, &shell_));
        PetscCall(MatShellSetOperation(shell_, MATOP_MULT, (void (*)(void))ChJacobianMult));
      }
      PetscCall(LocalTerms(phi, d2v_, true));
      PetscCall(TSSetIFunction(ts, res_, IFunctionImplicit, this));
      PetscCall(TSSetIJacobian(ts, shell_, shell_, IJacobianImplicit, this));
      if (!std::strcmp(type, TSARKIMEX)) PetscCall(TSARKIMEXSetFullyImplicit(ts, PETSC_TRUE));
      break;
    }
    PetscCall(Linearisation(phi, &jr));
    if (!jac_) PetscCall(MatDuplicate(jr, MAT_COPY_VALUES, &jac_));
    Mat amat = jac_;
    if (cp_.dynamics == Dynamics::LandauGinzburg && cp_.stat == CompositionStat::Projection)
      PetscCall(ProjectionCorrection(jac_, &amat));
    PetscCall(TSSetIFunction(ts, res_, IFunctionImplicit, this));
    PetscCall(TSSetIJacobian(ts, amat, jac_, IJacobianImplicit, this));
    if (!std::strcmp(type, TSARKIMEX)) PetscCall(TSARKIMEXSetFullyImplicit(ts, PETSC_TRUE));
    break;
  }
  case Formulation::Imex: {
    imex_b_ = true;
    {
      TSAdapt adapt;
      TSAdaptType atype;
      PetscCall(TSGetAdapt(ts, &adapt));
      PetscCall(TSAdaptGetType(adapt, &atype));
      if (!std::strcmp(type, TSARKIMEX) && std::strcmp(atype, TSADAPTNONE))
        PetscCall(PetscPrintf(comm, "Warning: -comp_formulation imex with -ts_adapt_type %s: PETSc's ARKIMEX roll-back of a rejected "
                                    "step does not keep the total composition (fixed steps do); use -ts_adapt_type none or the "
                                    "implicit formulation for conservation\n",
                              atype));
    }
    { // the stage equation is linear: one Newton step with a tight linear solve, unless -ksp_rtol is given
      const char *prefix;
      PetscBool set;
      PetscCall(KSPGetOptionsPrefix(ksp, &prefix));
      PetscCall(PetscOptionsHasName(nullptr, prefix, "-ksp_rtol", &set));
      if (!set) PetscCall(KSPSetTolerances(ksp, 1e-10, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT));
    }
    stab_ = cp_.imex_stab;
    if (stab_ < 0) { // the largest V*'' of the state, at least 0
      PetscReal dmax;
      PetscCall(LocalTerms(phi, d2v_, true));
      PetscCall(VecMax(d2v_, nullptr, &dmax));
      stab_ = std::max((double)dmax, 0.0);
    }
    PetscCall(VecSet(d2v_, stab_)); // the preconditioners' V*'' of the implicit part
    Mat k;
    PetscCall(StiffMatrix(&k));
    if (!jac_) PetscCall(MatDuplicate(k, MAT_COPY_VALUES, &jac_));
    PetscCall(TSSetIFunction(ts, res_, IFunctionImex, this));
    PetscCall(TSSetIJacobian(ts, jac_, jac_, IJacobianImex, this));
    PetscCall(TSSetRHSFunction(ts, res2_, RHSFunctionImex, this));
    break;
  }
  case Formulation::Explicit:
    PetscCall(Linearisation(phi, &jr));
    if (!jac_) PetscCall(MatDuplicate(jr, MAT_COPY_VALUES, &jac_));
    PetscCall(TSSetRHSFunction(ts, res2_, RHSFunctionFull, this));
    PetscCall(TSSetRHSJacobian(ts, jac_, jac_, RHSJacobianFull, this));
    break;
  default: SETERRQ(PetscObjectComm((PetscObject)ts), PETSC_ERR_SUP, "Unknown formulation");
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::OperatorsChanged(Mat lap, Vec h, TS ts, Vec phi) {
  PetscFunctionBeginUser;
  PetscCheck(h == h_, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_WRONGSTATE, "The curvature field is refilled in place");
  PetscCall(FillCoupling()); // dC/dphi follows the new curvature
  PetscCall(UseWeights(surface_->lumped_areas()));
  if (lap != lap_) { // a new pattern: every matrix made from L is made again
    for (Mat *m : {&b_, &jr_, &stiff_, &mixed_, &jac_, &lrc_}) PetscCall(MatDestroy(m));
    PetscCall(VecDestroy(&mixed_x_));
    PetscCall(VecDestroy(&mixed_b_));
    lap_ = lap;
    PetscCall(AttachFunctions(ts, phi));
  } else if (stiff_) { // same pattern, new values
    if (cp_.dynamics == Dynamics::CahnHilliard) PetscCall(MatMatMult(lap_, lap_, MAT_REUSE_MATRIX, PETSC_DEFAULT, &stiff_));
    else PetscCall(MatCopy(lap_, stiff_, SAME_NONZERO_PATTERN));
    PetscCall(ScaleStiff());
  }
  PetscCall(RefreshProducts());
  PetscCall(factored_.SetOperators(lap_, rw_)); // made again at its next set-up
  PetscFunctionReturn(0);
}

PetscErrorCode FitTimeSpan(TS ts) {
  PetscInt n;
  const PetscReal *times;
  PetscReal t0, tmax;
  PetscBool set;
  PetscFunctionBeginUser;
  PetscCall(TSGetTimeSpan(ts, &n, &times));
  if (n == 0) PetscFunctionReturn(0);
  PetscCall(TSGetTime(ts, &t0));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-ts_max_time", &tmax, &set));
  if (!set || tmax > times[n - 1]) tmax = times[n - 1];
  std::vector<PetscReal> kept(1, t0);
  for (PetscInt k = 0; k < n; ++k)
    if (times[k] > t0 && times[k] < tmax) kept.push_back(times[k]);
  if (tmax > t0) kept.push_back(tmax);
  if (kept.size() >= 2) PetscCall(TSSetTimeSpan(ts, (PetscInt)kept.size(), kept.data()));
  PetscCall(TSSetMaxTime(ts, tmax));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::CreateTS(Vec phi0, TS *ts) {
  MPI_Comm comm = PetscObjectComm((PetscObject)phi0);
  SNES snes;
  KSP ksp;
  PC pc;
  PetscMPIInt size;
  TSType type;
  double total = 0.0;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  PetscCall(TotalComposition(phi0, &total));
  mean0_ = total / total_weight_;
  if (cp_.dynamics == Dynamics::LandauGinzburg && cp_.stat == CompositionStat::Feedback) {
    PetscCall(ChemicalPotential(phi0, work_)); // start with d<phi>/dt = 0
    PetscScalar s;
    PetscCall(WeightedSum(work_, &s));
    alpha_ = -cp_.gamma * s / total_weight_;
  }
  PetscCall(TSCreate(comm, ts));
  PetscCall(TSSetApplicationContext(*ts, this));
  PetscCall(TSSetProblemType(*ts, TS_NONLINEAR));
  PetscCall(TSSetType(*ts, TSBDF));
  PetscCall(TSSetMaxTime(*ts, 700.0));
  PetscCall(TSSetTimeStep(*ts, 1e-3));
  PetscCall(TSSetExactFinalTime(*ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetMaxSNESFailures(*ts, -1));
  PetscCall(TSGetSNES(*ts, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPGetPC(ksp, &pc));
  if (cp_.dynamics == Dynamics::CahnHilliard && cp_.ch_pc != ChPreconditioner::Assembled) {
    PetscCall(KSPSetType(ksp, KSPGMRES));
    PetscCall(KSPSetTolerances(ksp, 1e-2, 1e-50, PETSC_DEFAULT, 500)); // inexact Newton
    // full Newton steps: GMRES (left-preconditioned, rtol 1e-2) need not give a descent direction
    // for ||F||, and the backtracking line search then fails the stage. At N = 1e6 from t = 6 to
    // 8 us that cost 29 steps (12 rejected, 10 of them by the line search) and 226 s, against 5
    // steps and 62 s with full steps; right preconditioning also avoids the failures but needs
    // 2.6x the GMRES iterations there. The TS error control rejects a step Newton got wrong.
    {
      SNESLineSearch ls;
      PetscCall(SNESGetLineSearch(snes, &ls));
      PetscCall(SNESLineSearchSetType(ls, SNESLINESEARCHBASIC));
    }
    PetscCall(KSPGMRESSetRestart(ksp, 100));
    PetscCall(PCSetType(pc, PCSHELL));
    PetscCall(PCShellSetContext(pc, this));
    PetscCall(PCShellSetSetUp(pc, ChPcSetUp));
    PetscCall(PCShellSetApply(pc, ChPcApply));
    PetscCall(PCShellSetName(pc, cp_.ch_pc == ChPreconditioner::Mixed ? "exact (phi, mu) block solve" : "shift (I - L S0)(I - S1 L)"));
  } else { // the LG Jacobian has the Laplacian's pattern: a direct solve is cheap
    PetscCall(KSPSetType(ksp, KSPPREONLY));
    PetscCall(PCSetType(pc, PCLU)); // the CH Jacobian is indefinite and ILU fails on it
    if (size > 1) PetscCall(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
  }
  PetscCall(TSSetFromOptions(*ts));
  PetscCall(FitTimeSpan(*ts));
  {
    PetscReal tmax, dt, atol, rtol;
    PetscCall(TSGetMaxTime(*ts, &tmax));
    PetscCall(TSGetTimeStep(*ts, &dt));
    PetscCall(TSGetTolerances(*ts, &atol, nullptr, &rtol, nullptr));
    PetscCall(CheckRange(comm, "-ts_max_time", tmax, 0.0, INFINITY, false, false, "us"));
    PetscCall(CheckRange(comm, "-ts_dt", dt, 0.0, tmax, false, true, "us (up to -ts_max_time)"));
    PetscCall(CheckRange(comm, "-ts_atol", atol, 0.0, INFINITY, false, false, ""));
    PetscCall(CheckRange(comm, "-ts_rtol", rtol, 0.0, INFINITY, true, false, ""));
  }
  PetscCall(TSGetType(*ts, &type));
  used_ = cp_.formulation;
  if (used_ == Formulation::Auto)
    used_ = IsExplicitType(type) ? Formulation::Explicit : !std::strcmp(type, TSARKIMEX) ? Formulation::Imex : Formulation::Implicit;
  PetscCheck(used_ != Formulation::Explicit || IsExplicitType(type), comm, PETSC_ERR_USER_INPUT,
             "-comp_formulation explicit needs an explicit -ts_type (euler, rk, ssp, mprk), not %s", type);
  PetscCheck(used_ == Formulation::Explicit || !IsExplicitType(type), comm, PETSC_ERR_USER_INPUT,
             "-ts_type %s is explicit: use -comp_formulation explicit or auto", type);
  PetscCheck(used_ != Formulation::Imex || !std::strcmp(type, TSARKIMEX) || !std::strcmp(type, TSROSW), comm,
             PETSC_ERR_USER_INPUT, "-comp_formulation imex needs -ts_type arkimex or rosw, not %s", type);
  {
    PetscReal tmax;
    PetscCall(TSGetMaxTime(*ts, &tmax));
    dt_floor_ = cp_.dt_min >= 0 ? cp_.dt_min : 1e-12 * tmax;
    floor_note_.clear();
    if (dt_floor_ > 0) PetscCall(TSSetPreStage(*ts, StepFloor));
  }
  PetscCall(AttachFunctions(*ts, phi0));
  ts_ = *ts;
  newton_clipped_ = false;
  const bool states = used_ != Formulation::Explicit && SolvesForStates(type);
  if (states && cp_.clip_guess) PetscCall(SNESSetComputeInitialGuess(snes, ClipGuess, this));
  if (states && (cp_.newton_bound >= 0 || cp_.dynamics == Dynamics::CahnHilliard)) {
    SNESLineSearch ls;
    PetscCall(SNESGetLineSearch(snes, &ls));
    PetscCall(SNESLineSearchSetPostCheck(ls, NewtonPostCheck, this));
  }
  if (used_ != Formulation::Explicit && cp_.newton_tol > 0) {
    PetscCall(SNESSetConvergenceTest(snes, NewtonConverged, this, nullptr));
  }
  PetscCall(TSSetPostStep(*ts, PostStep));
  PetscCall(TSSetFunctionDomainError(*ts, FiniteStage));
  PetscFunctionReturn(0);
}

} // namespace spamguv
