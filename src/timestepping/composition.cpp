#include "spamguv/timestepping/composition.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/timestepping/monitor.hpp"

#include <algorithm>
#include <cstring>

namespace spamguv {

static const std::vector<std::string> kDynamicsNames = {"ch", "lg"};
static const std::vector<std::string> kStatNames = {"feedback", "projection", "none"};

PetscErrorCode CompositionParams::SetFromOptions(MPI_Comm comm) {
  int d = (int)dynamics, s = (int)stat;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Composition dynamics", "spamguv");
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_dynamics",
                              "Dynamics: ch (Cahn-Hilliard, Eq 17) or lg (Landau-Ginzburg, Eq 14)",
                              kDynamicsNames, &d, nullptr));
  // each dynamics' own options are read only where they apply (all under -help)
  const bool help = PetscOptionsObject->printhelp, ch = (Dynamics)d == Dynamics::CahnHilliard;
  if (help || ch)
    PetscCall(PetscOptionsReal("-comp_mobility", "CH mobility M* (Table 1) [um^4/us]", nullptr,
                               mobility, &mobility, nullptr));
  if (help || !ch) {
    PetscCall(PetscOptionsReal("-comp_gamma", "LG coefficient Gamma* (Table 1) [um^2/us]", nullptr,
                               gamma, &gamma, nullptr));
    PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_stat",
                                "LG composition-stat: projection (exact), feedback (Eq 41) or none",
                                kStatNames, &s, nullptr));
  }
  if (help || (!ch && (CompositionStat)s == CompositionStat::Feedback))
    PetscCall(PetscOptionsReal(
        "-comp_stat_gain",
        "Integral gain K of the composition-stat, dalpha/dt = K (<phi> - <phi>_0) [1/us^2]",
        nullptr, stat_gain, &stat_gain, nullptr));
  PetscOptionsEnd();
  dynamics = (Dynamics)d;
  stat = (CompositionStat)s;
  PetscCall(noise.SetFromOptions(comm));
  PetscCall(solver.SetFromOptions(comm, dynamics == Dynamics::CahnHilliard));
  PetscCall(stepper.SetFromOptions(comm));
  PetscCall(fault.SetFromOptions(comm));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckRange(comm, "-comp_mobility", mobility, 0.0, INFINITY, false, false, "um^4/us"));
  PetscCall(CheckRange(comm, "-comp_gamma", gamma, 0.0, INFINITY, false, false, "um^2/us"));
  PetscCall(CheckRange(comm, "-comp_stat_gain", stat_gain, 0.0, INFINITY, true, false, "1/us^2"));
  PetscCall(noise.Check(comm));
  PetscCall(solver.Check(comm));
  PetscCall(stepper.Check(comm));
  PetscCall(fault.Check(comm));
  PetscFunctionReturn(0);
}

CompositionProblem::~CompositionProblem() {
  MatDestroy(&dmu_);
  MatDestroy(&drhs_);
  MatDestroy(&jac_);
  MatDestroy(&shell_);
  MatDestroy(&lrc_);
  MatDestroy(&lrc_u_);
  MatDestroy(&lrc_v_);
  VecDestroy(&coupling_);
  VecDestroy(&work_);
  VecDestroy(&rw_);
  VecDestroy(&work2_);
  VecDestroy(&res_);
  VecDestroy(&res2_);
  VecDestroy(&d2v_);
  MatDestroy(&lap_sell_);
  VecDestroy(&noise_unit_);
}

PetscErrorCode CompositionProblem::Setup(const SpamSurface &surface, Mat lap, Vec h,
                                         const FreeEnergyParams &fe,
                                         const CompositionParams &params, double area) {
  PetscFunctionBeginUser;
  PetscCall(fe.Check(surface.particles().comm()));
  PetscCall(params.Check(surface.particles().comm()));
  PetscCheck(fe.coupling == Coupling::None || h, surface.particles().comm(),
             PETSC_ERR_ARG_WRONGSTATE, "Curvature coupling needs the curvature field");
  surface_ = &surface;
  fe_ = fe;
  params_ = params;
  lap_ = lap;
  h_ = h;
  n_ = surface.particles().size();
  weight_ = area / n_;
  PetscCall(UseWeights(surface.lumped_areas()));
  PetscCall(MatCreateVecs(lap, &work_, &work2_));
  PetscCall(RefreshProducts());
  PetscCall(SetPcOperators());
  PetscCall(VecDuplicate(work_, &coupling_));
  PetscCall(VecSet(coupling_, 0.0));
  PetscCall(FillCoupling()); // dC/dphi does not depend on phi: computed once per geometry
  if (params_.noise.on()) PetscCall(SetUpNoise());
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::FillCoupling() {
  const PetscScalar *hh;
  PetscScalar *c;
  PetscInt nl;
  PetscFunctionBeginUser;
  if (h_) {
    PetscCall(VecGetLocalSize(h_, &nl));
    PetscCall(VecGetArrayRead(h_, &hh));
    PetscCall(VecGetArray(coupling_, &c));
    for (PetscInt i = 0; i < nl; ++i)
      c[i] = fe_.dC(hh[i]);
    PetscCall(VecRestoreArray(coupling_, &c));
    PetscCall(VecRestoreArrayRead(h_, &hh));
    PetscCall(VecNorm(coupling_, NORM_INFINITY, &coupling_max_));
  }
  double lo, hi; // the physical range follows the coupling
  PhysicalRange(&lo, &hi);
  steps_.SetRange(lo, hi);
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
  for (PetscInt i = 0; i < nl; ++i)
    o[i] = second ? fe_.d2V(p[i]) : fe_.dV(p[i]) + c[i];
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
  if (params_.solver.sell_products)
    PetscCall(MatConvert(lap_, MATSELL, MAT_INITIAL_MATRIX, &lap_sell_));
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
  if (params_.dynamics == Dynamics::CahnHilliard) {
    PetscCall(MatMult(Products(), work_, r));
    PetscCall(VecScale(r, params_.mobility));
  } else {
    PetscCall(VecCopy(work_, r));
    PetscCall(VecScale(r, -params_.gamma));
    if (params_.stat == CompositionStat::Feedback) PetscCall(VecShift(r, -alpha_));
    if (params_.stat == CompositionStat::Projection) {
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
  if (!dmu_)
    PetscCall(MatDuplicate(lap_, MAT_COPY_VALUES, &dmu_));
  else
    PetscCall(MatCopy(lap_, dmu_, SAME_NONZERO_PATTERN));
  PetscCall(MatScale(dmu_, -fe_.kappa));
  if (!d2v_) PetscCall(VecDuplicate(work_, &d2v_));
  PetscCall(LocalTerms(phi, d2v_, true));
  PetscCall(MatDiagonalSet(dmu_, d2v_, ADD_VALUES));
  if (params_.dynamics == Dynamics::CahnHilliard) {
    PetscCall(MatMatMult(lap_, dmu_, drhs_ ? MAT_REUSE_MATRIX : MAT_INITIAL_MATRIX, PETSC_DEFAULT,
                         &drhs_));
    PetscCall(MatScale(drhs_, params_.mobility));
  } else {
    if (!drhs_)
      PetscCall(MatDuplicate(dmu_, MAT_COPY_VALUES, &drhs_));
    else
      PetscCall(MatCopy(dmu_, drhs_, SAME_NONZERO_PATTERN));
    PetscCall(MatScale(drhs_, -params_.gamma));
  }
  *j = drhs_;
  PetscFunctionReturn(0);
}

// The exact projection makes dR/dphi = -Gamma* (B - 1 (1^T B) / N): a sparse part (pmat) plus a
// rank-one term, applied matrix-free through MATLRC; the preconditioner sees the sparse part.
PetscErrorCode CompositionProblem::ProjectionCorrection(Mat pmat, Mat *amat) {
  PetscFunctionBeginUser;
  if (!lrc_) {
    PetscInt nl;
    PetscCall(MatGetLocalSize(pmat, &nl, nullptr));
    PetscCall(MatCreateDense(PetscObjectComm((PetscObject)pmat), nl, PETSC_DECIDE, n_, 1, nullptr,
                             &lrc_u_));
    PetscCall(MatDuplicate(lrc_u_, MAT_DO_NOT_COPY_VALUES, &lrc_v_));
    PetscCall(MatCreateLRC(pmat, lrc_u_, nullptr, lrc_v_, &lrc_));
  }
  Vec ucol, vcol;
  PetscCall(MatDenseGetColumnVecWrite(lrc_u_, 0, &ucol));
  PetscCall(VecSet(ucol, -params_.gamma /
                             total_weight_)); // the Jacobian's term -(Gamma*/sum W) 1 (B^T W 1)^T
  PetscCall(MatDenseRestoreColumnVecWrite(lrc_u_, 0, &ucol));
  PetscCall(MatDenseGetColumnVecWrite(lrc_v_, 0, &vcol));
  if (rw_)
    PetscCall(VecCopy(rw_, work_));
  else
    PetscCall(VecSet(work_, 1.0));
  PetscCall(MatMultTranspose(dmu_, work_, vcol));
  PetscCall(MatDenseRestoreColumnVecWrite(lrc_v_, 0, &vcol));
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

// Before every stage, retries included (StepControl::CheckFloor).
PetscErrorCode CompositionProblem::PreStage(TS ts, PetscReal) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &p));
  PetscCall(p->steps_.CheckFloor(ts));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::IFunctionImplicit(TS ts, PetscReal t, Vec u, Vec udot, Vec f,
                                                     void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  p->steps_.CountCall();
  PetscCall(p->RightHandSide(u, f));
  PetscCall(p->params_.fault.Apply(t, f));
  if (p->noise_unit_) { // R + eta / dt, eta = sqrt(dt) (the step's unit increment)
    PetscReal dt;
    PetscCall(TSGetTimeStep(ts, &dt)); // a retried step is shorter: its increment too
    PetscCall(VecAXPY(f, 1.0 / std::sqrt(dt), p->noise_unit_));
  }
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
  PetscCall(VecAXPBY(y, p->shift_, -p->params_.mobility, x));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::IJacobianImplicit(TS, PetscReal, Vec u, Vec, PetscReal shift,
                                                     Mat a, Mat pmat, void *ctx) {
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
  if (p->params_.dynamics == Dynamics::LandauGinzburg &&
      p->params_.stat == CompositionStat::Projection) {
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
  p->steps_.CountCall();
  PetscCall(MatMult(p->imex_.matrix(), u, f));
  PetscCall(VecAYPX(f, -1.0, udot)); // F = udot - K u
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::IJacobianImex(TS, PetscReal, Vec, Vec, PetscReal shift, Mat,
                                                 Mat pmat, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  p->shift_ = shift;
  PetscCall(ShiftMinus(p->imex_.matrix(), shift, pmat));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::RHSFunctionImex(TS, PetscReal t, Vec u, Vec g, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  p->steps_.CountCall();
  PetscCall(p->ExplicitPart(u, g));
  PetscCall(p->params_.fault.Apply(t, g));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::RHSFunctionFull(TS, PetscReal t, Vec u, Vec g, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  p->steps_.CountCall();
  PetscCall(p->RightHandSide(u, g));
  PetscCall(p->params_.fault.Apply(t, g));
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
  if (areas) {
    PetscScalar sum;
    PetscCall(VecDuplicate(areas, &rw_));
    PetscCall(VecCopy(areas, rw_));
    PetscCall(VecSum(rw_, &sum));
    weight_ = PetscRealPart(sum) / n_;
    PetscCall(VecScale(rw_, 1.0 / weight_));
    PetscCall(VecSum(rw_, &sum));
    total_weight_ = PetscRealPart(sum);
  }
  guards_.SetConservation(params_.dynamics == Dynamics::CahnHilliard, rw_, total_weight_);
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
  PetscCallMPI(
      MPIU_Allreduce(loc, glob, 3, MPI_DOUBLE, MPI_SUM, PetscObjectComm((PetscObject)phi)));
  e->mixing = weight_ * glob[0];
  e->demixing = weight_ * glob[1];
  e->coupling = weight_ * glob[2];
  e->seed_eq46 =
      (2.0 * glob[0] / fe_.kappa + glob[1] + glob[2]); // sum_j (|grad phi_j|^2 + V*_j + C_j)
  PetscFunctionReturn(0);
}

} // namespace spamguv
