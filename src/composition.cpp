#include "spamguv/composition.hpp"

#include "spamguv/checks.hpp"

#include <cstring>

namespace spamguv {

static const std::vector<std::string> kDynamicsNames = {"ch", "lg"};
static const std::vector<std::string> kStatNames = {"feedback", "projection", "none"};
static const std::vector<std::string> kFormulationNames = {"auto", "implicit", "imex", "explicit"};

PetscErrorCode CompositionParams::SetFromOptions(MPI_Comm comm) {
  int d = (int)dynamics, s = (int)stat, f = (int)formulation;
  int pcv = (int)ch_pc;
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
                              "CH linear solves: factored (shift (I - s L)^2, -fact_ KSP), mixed (exact (phi, mu) block solve, "
                              "-mixed_ KSP) or assembled (-pc_type on the Jacobian)",
                              {"mixed", "factored", "assembled"}, &pcv, nullptr));
  PetscOptionsEnd();
  ch_pc = (ChPreconditioner)pcv;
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
  PetscFunctionReturn(0);
}

CompositionProblem::~CompositionProblem() {
  MatDestroy(&lap2_);
  MatDestroy(&b_);
  MatDestroy(&jr_);
  MatDestroy(&jac_);
  MatDestroy(&stiff_);
  MatDestroy(&lrc_);
  MatDestroy(&u_);
  MatDestroy(&v_);
  VecDestroy(&coupling_);
  VecDestroy(&work_);
  VecDestroy(&work2_);
  VecDestroy(&res_);
  VecDestroy(&res2_);
  MatDestroy(&fact_);
  MatDestroy(&factor_);
  KSPDestroy(&inner_);
  VecDestroy(&mixed_x_);
  VecDestroy(&d2v_);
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
  if (!fact_) {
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
                           onz.data(), &fact_));
    PetscCall(MatCreateVecs(fact_, &mixed_x_, &mixed_b_));
  }
  const PetscScalar *f2 = nullptr;
  if (!imex_b_) PetscCall(VecGetArrayRead(d2v_, &f2)); // V*'' at the linearisation point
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
    PetscCall(MatSetValues(fact_, 1, &rphi, nc + 1, c2.data(), v2.data(), INSERT_VALUES));
    bool diag = false;
    for (PetscInt k = 0; k < nc; ++k) {
      c2[k] = 2 * cols[k];
      v2[k] = fe_.kappa * vals[k] - (cols[k] == i && f2 ? f2[i - rstart] : 0.0); // -B
      diag |= cols[k] == i;
    }
    PetscCheck(diag, PETSC_COMM_SELF, PETSC_ERR_PLIB, "Laplacian row without a diagonal entry");
    c2[nc] = rmu;
    v2[nc] = 1.0;
    PetscCall(MatSetValues(fact_, 1, &rmu, nc + 1, c2.data(), v2.data(), INSERT_VALUES));
    PetscCall(MatRestoreRow(lap_, i, &nc, &cols, &vals));
  }
  if (f2) PetscCall(VecRestoreArrayRead(d2v_, &f2));
  PetscCall(MatAssemblyBegin(fact_, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(fact_, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChPcSetUp(PC pc) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  if (p->cp_.ch_pc == ChPreconditioner::Mixed) {
    PetscCall(p->AssembleMixed());
    PetscCall(p->SetUpInnerSolver(pc, "mixed_", p->fact_));
    PetscFunctionReturn(0);
  }
  // P = shift (I - s L)^2 = shift I - 2 sqrt(M* kappa shift) L + M* kappa L^2. P depends on the
  // shift alone: the factorisation is kept while the shift stays within a factor of 1.5 of the one
  // it was made for (GMRES absorbs the difference)
  if (p->factor_ && !p->refactor_ && std::abs(std::log(p->shift_ / p->fact_shift_)) < std::log(1.5)) PetscFunctionReturn(0);
  p->refactor_ = false;
  p->fact_shift_ = p->shift_;
  p->s_ = std::sqrt(p->cp_.mobility * p->fe_.kappa / p->shift_);
  if (!p->factor_) PetscCall(MatDuplicate(p->lap_, MAT_COPY_VALUES, &p->factor_));
  else PetscCall(MatCopy(p->lap_, p->factor_, SAME_NONZERO_PATTERN));
  PetscCall(MatScale(p->factor_, -p->s_));
  PetscCall(MatShift(p->factor_, 1.0));
  PetscCall(p->SetUpInnerSolver(pc, "fact_", p->factor_));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::SetUpInnerSolver(PC pc, const char prefix[], Mat a) {
  PetscFunctionBeginUser;
  if (!inner_) {
    PC ipc;
    PetscMPIInt size;
    PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)pc), &size));
    PetscCall(KSPCreate(PetscObjectComm((PetscObject)pc), &inner_));
    PetscCall(KSPSetOptionsPrefix(inner_, prefix));
    PetscCall(KSPSetType(inner_, KSPPREONLY));
    PetscCall(KSPGetPC(inner_, &ipc));
    PetscCall(PCSetType(ipc, PCLU));
    if (size > 1) PetscCall(PCFactorSetMatSolverType(ipc, MATSOLVERMUMPS));
    PetscCall(KSPSetFromOptions(inner_));
  }
  PetscCall(KSPSetOperators(inner_, a, a));
  PetscCall(KSPSetUp(inner_));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChPcApply(PC pc, Vec x, Vec y) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  if (p->cp_.ch_pc == ChPreconditioner::Mixed) {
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
    PetscCall(KSPSolve(p->inner_, p->mixed_b_, p->mixed_x_));
    PetscCall(VecGetArrayRead(p->mixed_x_, &in));
    PetscCall(VecGetArray(y, &out));
    for (PetscInt i = 0; i < nl; ++i) out[i] = in[2 * i];
    PetscCall(VecRestoreArray(y, &out));
    PetscCall(VecRestoreArrayRead(p->mixed_x_, &in));
  } else {
    PetscCall(KSPSolve(p->inner_, x, p->work2_));
    PetscCall(KSPSolve(p->inner_, p->work2_, y));
    PetscCall(VecScale(y, 1.0 / p->fact_shift_));
  }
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
  PetscCall(MatCreateVecs(lap, &work_, &work2_));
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

PetscErrorCode CompositionProblem::ChemicalPotential(Vec phi, Vec mu) const {
  PetscFunctionBeginUser;
  PetscCall(LocalTerms(phi, work2_, false));
  PetscCall(MatMult(lap_, phi, mu));
  PetscCall(VecAYPX(mu, -fe_.kappa, work2_)); // mu = -kappa L phi + V*' + dC
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::RightHandSide(Vec phi, Vec r) const {
  PetscFunctionBeginUser;
  PetscCall(ChemicalPotential(phi, work_));
  if (cp_.dynamics == Dynamics::CahnHilliard) {
    PetscCall(MatMult(lap_, work_, r));
    PetscCall(VecScale(r, cp_.mobility));
  } else {
    PetscCall(VecCopy(work_, r));
    PetscCall(VecScale(r, -cp_.gamma));
    if (cp_.stat == CompositionStat::Feedback) PetscCall(VecShift(r, -alpha_));
    if (cp_.stat == CompositionStat::Projection) {
      PetscScalar s;
      PetscCall(VecSum(r, &s));
      PetscCall(VecShift(r, -s / n_));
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
PetscErrorCode CompositionProblem::StiffMatrix(Mat *k) {
  PetscFunctionBeginUser;
  if (!stiff_) {
    if (cp_.dynamics == Dynamics::CahnHilliard) {
      PetscCall(MatMatMult(lap_, lap_, MAT_INITIAL_MATRIX, PETSC_DEFAULT, &stiff_));
      PetscCall(MatScale(stiff_, -cp_.mobility * fe_.kappa));
    } else {
      PetscCall(MatDuplicate(lap_, MAT_COPY_VALUES, &stiff_));
      PetscCall(MatScale(stiff_, cp_.gamma * fe_.kappa));
    }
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
  PetscCall(VecSet(ucol, -cp_.gamma / n_)); // the Jacobian's term -(Gamma*/N) 1 (B^T 1)^T
  PetscCall(MatDenseRestoreColumnVecWrite(u_, 0, &ucol));
  PetscCall(MatDenseGetColumnVecWrite(v_, 0, &vcol));
  PetscCall(VecSet(work_, 1.0));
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

PetscErrorCode CompositionProblem::IFunctionImplicit(TS, PetscReal, Vec u, Vec udot, Vec f, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(p->RightHandSide(u, f));
  PetscCall(VecAYPX(f, -1.0, udot)); // F = udot - R(u)
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::IJacobianImplicit(TS, PetscReal, Vec u, Vec, PetscReal shift, Mat a, Mat pmat,
                                                     void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  Mat jr;
  PetscFunctionBeginUser;
  p->shift_ = shift;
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

PetscErrorCode CompositionProblem::RHSFunctionImex(TS, PetscReal, Vec u, Vec g, void *ctx) {
  return static_cast<CompositionProblem *>(ctx)->ExplicitPart(u, g);
}

PetscErrorCode CompositionProblem::RHSFunctionFull(TS, PetscReal, Vec u, Vec g, void *ctx) {
  return static_cast<CompositionProblem *>(ctx)->RightHandSide(u, g);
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
    p->alpha_ += p->cp_.stat_gain * (t - t0) * (total / p->n_ - p->mean0_); // integral feedback (Eq 41)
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
  PetscCall(VecSum(phi, &s));
  *total = s;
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
  for (PetscInt i = 0; i < nl; ++i) {
    loc[0] += -0.5 * fe_.kappa * p[i] * lp[i];
    loc[1] += fe_.V(p[i]);
    loc[2] += hh ? fe_.C(p[i], hh[i]) : 0.0;
  }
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

PetscErrorCode CompositionProblem::AttachFunctions(TS ts, Vec phi) {
  TSType type;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  Mat jr;
  PetscCall(Linearisation(phi, &jr));
  if (!res_) PetscCall(VecDuplicate(phi, &res_));
  if (!res2_) PetscCall(VecDuplicate(phi, &res2_));
  switch (used_) {
  case Formulation::Implicit: {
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
    Mat k;
    PetscCall(StiffMatrix(&k));
    if (!jac_) PetscCall(MatDuplicate(k, MAT_COPY_VALUES, &jac_));
    PetscCall(TSSetIFunction(ts, res_, IFunctionImex, this));
    PetscCall(TSSetIJacobian(ts, jac_, jac_, IJacobianImex, this));
    PetscCall(TSSetRHSFunction(ts, res2_, RHSFunctionImex, this));
    break;
  }
  case Formulation::Explicit:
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
  if (lap != lap_) { // a new pattern: every matrix made from L is made again
    for (Mat *m : {&lap2_, &b_, &jr_, &stiff_, &factor_, &fact_, &jac_, &lrc_}) PetscCall(MatDestroy(m));
    PetscCall(VecDestroy(&mixed_x_));
    PetscCall(VecDestroy(&mixed_b_));
    lap_ = lap;
    PetscCall(AttachFunctions(ts, phi));
  } else if (stiff_) { // same pattern, new values
    if (cp_.dynamics == Dynamics::CahnHilliard) PetscCall(MatMatMult(lap_, lap_, MAT_REUSE_MATRIX, PETSC_DEFAULT, &stiff_));
    else PetscCall(MatCopy(lap_, stiff_, SAME_NONZERO_PATTERN));
    PetscCall(MatScale(stiff_, cp_.dynamics == Dynamics::CahnHilliard ? -cp_.mobility * fe_.kappa : cp_.gamma * fe_.kappa));
  }
  refactor_ = true; // the factored preconditioner is made again at its next set-up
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
  mean0_ = total / n_;
  if (cp_.dynamics == Dynamics::LandauGinzburg && cp_.stat == CompositionStat::Feedback) {
    PetscCall(ChemicalPotential(phi0, work_)); // start with d<phi>/dt = 0
    PetscScalar s;
    PetscCall(VecSum(work_, &s));
    alpha_ = -cp_.gamma * s / n_;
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
    PetscCall(KSPSetTolerances(ksp, 1e-10, 1e-50, PETSC_DEFAULT, 500));
    PetscCall(KSPGMRESSetRestart(ksp, 100));
    PetscCall(PCSetType(pc, PCSHELL));
    PetscCall(PCShellSetContext(pc, this));
    PetscCall(PCShellSetSetUp(pc, ChPcSetUp));
    PetscCall(PCShellSetApply(pc, ChPcApply));
    PetscCall(PCShellSetName(pc, cp_.ch_pc == ChPreconditioner::Mixed ? "exact (phi, mu) block solve" : "shift (I - s L)^2"));
  } else { // the LG Jacobian has the Laplacian's pattern: a direct solve is cheap
    PetscCall(KSPSetType(ksp, KSPPREONLY));
    PetscCall(PCSetType(pc, PCLU)); // the CH Jacobian is indefinite and ILU fails on it
    if (size > 1) PetscCall(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
  }
  PetscCall(TSSetFromOptions(*ts));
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
  PetscCall(AttachFunctions(*ts, phi0));
  PetscCall(TSSetPostStep(*ts, PostStep));
  PetscCall(TSSetFunctionDomainError(*ts, FiniteStage));
  PetscFunctionReturn(0);
}

} // namespace spamguv
