// The composition problem's set-up and its TS functions and Jacobians (composition.hpp).
#include "spamguv/timestepping/composition.hpp"

#include <cmath>

namespace spamguv {

CompositionProblem::~CompositionProblem() {
  MatDestroy(&jac_);
  MatDestroy(&shell_);
  MatDestroy(&lrc_);
  MatDestroy(&lrc_u_);
  MatDestroy(&lrc_v_);
  VecDestroy(&res_);
  VecDestroy(&res2_);
  VecDestroy(&d2v_);
  VecDestroy(&work_);
  VecDestroy(&work2_);
  VecDestroy(&noise_unit_);
}

PetscErrorCode CompositionProblem::Setup(const SpamSurface &surface, Mat lap, Vec h,
                                         const FreeEnergyParams &fe,
                                         const CompositionParams &params, double area) {
  PetscFunctionBeginUser;
  PetscCall(model_.Setup(surface, lap, h, fe, params, area));
  PetscCall(MatCreateVecs(lap, &work_, &work2_));
  PetscCall(ModelChanged());
  PetscFunctionReturn(0);
}

// What the wiring takes from the model after each change of its operators: the CH
// preconditioner's L and weights, the conserved sum Newton restores, the physical range of the
// stages, and the noise's covariance.
PetscErrorCode CompositionProblem::ModelChanged() {
  double lo, hi;
  PetscFunctionBeginUser;
  PetscCall(SetPcOperators());
  guards_.SetConservation(params().dynamics == Dynamics::CahnHilliard, model_.relative_weights(),
                          model_.total_weight());
  model_.PhysicalRange(&lo, &hi);
  steps_.SetRange(lo, hi);
  if (params().stepper.range_margin >= 0) guards_.SetPhysicalRange(lo, hi);
  if (params().noise.on()) PetscCall(SetUpNoise());
  PetscFunctionReturn(0);
}

// The exact projection makes dR/dphi = -Gamma* (B - 1 (1^T B) / N): a sparse part (pmat) plus a
// rank-one term, applied matrix-free through MATLRC; the preconditioner sees the sparse part.
PetscErrorCode CompositionProblem::ProjectionCorrection(Mat pmat, Mat *amat) {
  PetscFunctionBeginUser;
  if (!lrc_) {
    PetscInt nl;
    PetscCall(MatGetLocalSize(pmat, &nl, nullptr));
    PetscCall(MatCreateDense(PetscObjectComm((PetscObject)pmat), nl, PETSC_DECIDE, model_.size(), 1,
                             nullptr, &lrc_u_));
    PetscCall(MatDuplicate(lrc_u_, MAT_DO_NOT_COPY_VALUES, &lrc_v_));
    PetscCall(MatCreateLRC(pmat, lrc_u_, nullptr, lrc_v_, &lrc_));
  }
  Vec ucol, vcol;
  PetscCall(MatDenseGetColumnVecWrite(lrc_u_, 0, &ucol));
  // the Jacobian's term -(Gamma*/sum W) 1 (B^T W 1)^T
  PetscCall(VecSet(ucol, -params().gamma / model_.total_weight()));
  PetscCall(MatDenseRestoreColumnVecWrite(lrc_u_, 0, &ucol));
  PetscCall(MatDenseGetColumnVecWrite(lrc_v_, 0, &vcol));
  PetscCall(model_.ProjectionColumn(vcol));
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
  PetscCall(p->model_.RightHandSide(u, f));
  PetscCall(p->params().fault.Apply(t, f));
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
  PetscCall(MatMult(p->model_.products(), x, p->work_));
  PetscCall(VecScale(p->work_, -p->model_.free_energy().kappa));
  PetscCall(VecPointwiseMult(p->work2_, p->d2v_, x));
  PetscCall(VecAXPY(p->work_, 1.0, p->work2_)); // B x
  PetscCall(MatMult(p->model_.products(), p->work_, y));
  PetscCall(VecAXPBY(y, p->shift_, -p->params().mobility, x));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::IJacobianImplicit(TS, PetscReal, Vec u, Vec, PetscReal shift,
                                                     Mat a, Mat pmat, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  Mat jr;
  PetscFunctionBeginUser;
  p->shift_ = shift;
  if (p->shell_) { // only V*'' at u is needed; the assembly marks the operator as changed
    PetscCall(p->model_.LocalTerms(u, p->d2v_, true));
    PetscCall(MatAssemblyBegin(pmat, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(pmat, MAT_FINAL_ASSEMBLY));
    PetscFunctionReturn(0);
  }
  PetscCall(p->model_.Linearisation(u, &jr));
  PetscCall(ShiftMinus(jr, shift, pmat));
  if (p->params().dynamics == Dynamics::LandauGinzburg &&
      p->params().stat == CompositionStat::Projection) {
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
  PetscCall(p->params().fault.Apply(t, g));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::RHSFunctionFull(TS, PetscReal t, Vec u, Vec g, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  PetscFunctionBeginUser;
  p->steps_.CountCall();
  PetscCall(p->model_.RightHandSide(u, g));
  PetscCall(p->params().fault.Apply(t, g));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::RHSJacobianFull(TS, PetscReal, Vec u, Mat, Mat pmat, void *ctx) {
  auto *p = static_cast<CompositionProblem *>(ctx);
  Mat jr;
  PetscFunctionBeginUser;
  PetscCall(p->model_.Linearisation(u, &jr));
  PetscCall(MatCopy(jr, pmat, SAME_NONZERO_PATTERN));
  PetscFunctionReturn(0);
}

} // namespace spamguv
