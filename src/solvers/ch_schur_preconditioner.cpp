#include "spamguv/solvers/ch_schur_preconditioner.hpp"

#include "spamguv/core/common.hpp"
#include "spamguv/solvers/ch_preconditioner.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace spamguv {

ChSchurPreconditioner::~ChSchurPreconditioner() {
  for (int k = 0; k < 2; ++k) {
    MatDestroy(&factor_[k]);
    KSPDestroy(&ksp_[k]);
  }
  MatDestroy(&stiff_);
  VecDestroy(&ones_);
  VecDestroy(&t_);
  VecDestroy(&z_);
  if (eig_) VecDestroyVecs(4, &eig_);
}

PetscErrorCode ChSchurPreconditioner::SetOperators(Mat lap, Vec weights) {
  PetscFunctionBeginUser;
  if (lap != lap_) { // a new pattern
    for (int k = 0; k < 2; ++k)
      PetscCall(MatDestroy(&factor_[k]));
    if (eig_) PetscCall(VecDestroyVecs(4, &eig_));
    PetscCall(MatDestroy(&stiff_));
    if (!t_) {
      PetscCall(MatCreateVecs(lap, &t_, &z_));
      PetscCall(VecDuplicate(t_, &ones_));
    }
  }
  lap_ = lap;
  w_ = weights;
  if (w_)
    PetscCall(VecCopy(w_, ones_));
  else
    PetscCall(VecSet(ones_, 1.0));
  PetscScalar s;
  PetscCall(VecSum(ones_, &s));
  total_weight_ = PetscRealPart(s);
  if (!stiff_)
    PetscCall(MatDuplicate(lap_, MAT_COPY_VALUES, &stiff_));
  else
    PetscCall(MatCopy(lap_, stiff_, SAME_NONZERO_PATTERN));
  PetscCall(MatScale(stiff_, -1.0));
  if (w_) PetscCall(MatDiagonalScale(stiff_, w_, nullptr));
  // the hierarchy follows K; the KSPs are made again on it
  if (use_hierarchy_) {
    PetscCall(hierarchy_.Build(stiff_));
    for (int k = 0; k < 2; ++k)
      PetscCall(KSPDestroy(&ksp_[k]));
  }
  remake_ = true;
  PetscFunctionReturn(0);
}

// Each factor's solver is a KSP of its own prefix. On the hierarchy (the default) both are two
// V-cycles of PCMG on one hierarchy of K (SurfaceHierarchy): a V-cycle reduces the residual of
// K + W D by at most 0.3 for every D >= 0 (test_surface_hierarchy.cpp), so two reduce it tenfold,
// and Richardson without norms keeps the preconditioner linear for GMRES. Without it, each is
// applied once (preonly): one AMG V-cycle for the shifted Laplacian
// (options/defaults/surface-amg.opts) and ILU (additive Schwarz on more than one rank) for the
// Hessian factor (ch-hessian.opts), which gets the surface multigrid's settings too, for
// -ch_hessian_pc_type hypre. Options of the two prefixes win.
PetscErrorCode ChSchurPreconditioner::MakeKsp(int k, const char *prefix) {
  PetscFunctionBeginUser;
  const bool fresh = !ksp_[k];
  if (fresh) {
    PC pc;
    PetscMPIInt size;
    PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)lap_), &size));
    PetscCall(KSPCreate(PetscObjectComm((PetscObject)lap_), &ksp_[k]));
    PetscCall(KSPSetOptionsPrefix(ksp_[k], prefix));
    PetscCall(KSPGetPC(ksp_[k], &pc));
    if (use_hierarchy_) {
      PetscCall(KSPSetType(ksp_[k], KSPRICHARDSON));
      PetscCall(KSPSetTolerances(ksp_[k], PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, 2));
      PetscCall(KSPSetNormType(ksp_[k], KSP_NORM_NONE));
      PetscCall(KSPSetConvergenceTest(ksp_[k], KSPConvergedSkip, nullptr, nullptr));
      PetscCall(hierarchy_.Configure(pc));
    } else {
      PetscCall(KSPSetType(ksp_[k], KSPPREONLY));
      if (k == 0)
        PetscCall(SetSurfaceMultigrid(pc));
      else
        PetscCall(PCSetType(pc, size > 1 ? PCASM : PCILU));
    }
  }
  PetscCall(KSPSetOperators(ksp_[k], factor_[k], factor_[k]));
  if (use_hierarchy_) {
    if (fresh) PetscCall(KSPSetFromOptions(ksp_[k]));
    PetscCall(KSPSetUp(ksp_[k]));
  } else if (k == 0)
    PetscCall(KSPSetUpWithDefaults(ksp_[k], "surface-amg", fresh));
  else
    PetscCall(KSPSetUpWithDefaults(ksp_[k], {"ch-hessian", "surface-amg"}, fresh));
  ++made_[k];
  PetscFunctionReturn(0);
}

PetscErrorCode ChSchurPreconditioner::MakeHessianFactor(double kappa, double beta, Vec d2v) {
  PetscFunctionBeginUser;
  if (!factor_[1])
    PetscCall(MatDuplicate(stiff_, MAT_COPY_VALUES, &factor_[1]));
  else
    PetscCall(MatCopy(stiff_, factor_[1], SAME_NONZERO_PATTERN));
  PetscCall(MatScale(factor_[1], kappa));
  PetscCall(ShiftedHessianDiagonal(kappa * beta, d2v));
  PetscCall(MatDiagonalSet(factor_[1], t_, ADD_VALUES));
  PetscCall(MakeKsp(1, "ch_hessian_"));
  PetscFunctionReturn(0);
}

// t_ = W (D + c), D = V'' (0 without d2v): the diagonal part of the Hessian shifted by c W
PetscErrorCode ChSchurPreconditioner::ShiftedHessianDiagonal(double c, Vec d2v) {
  PetscFunctionBeginUser;
  if (d2v)
    PetscCall(VecCopy(d2v, t_));
  else
    PetscCall(VecSet(t_, 0.0));
  PetscCall(VecShift(t_, c));
  PetscCall(VecPointwiseMult(t_, t_, ones_));
  PetscFunctionReturn(0);
}

// y = (kappa K + W (D + c)) x, the Hessian shifted by c W, without assembling it
PetscErrorCode ChSchurPreconditioner::ApplyShiftedHessian(double kappa, double c, Vec d2v, Vec x,
                                                          Vec y) {
  PetscFunctionBeginUser;
  PetscCall(MatMult(stiff_, x, y));
  PetscCall(VecScale(y, kappa));
  PetscCall(ShiftedHessianDiagonal(c, d2v));
  PetscCall(VecPointwiseMult(t_, t_, x));
  PetscCall(VecAXPY(y, 1.0, t_));
  PetscFunctionReturn(0);
}

// The smallest eigenvalue of A x = mu W x (A = kappa K + W (D + c), SPD) by preconditioned
// steepest descent with a two-term Rayleigh-Ritz step, ksp_[1] as the preconditioner. The Ritz
// value is an upper bound of mu_min. The vector is kept from the last stage (first: V''), so one
// step per stage tracks it: through spinodal growth at N = 256000 and from the t = 2e5 state of
// PFHub 1(d) one, three and six steps gave the same iterations to within 0.01%
// (docs/performance.md).
PetscErrorCode ChSchurPreconditioner::EstimateSmallestEigenvalue(double kappa, double c, Vec d2v,
                                                                 double *mu) {
  PetscFunctionBeginUser;
  if (!eig_) {
    PetscCall(VecDuplicateVecs(t_, 4, &eig_));
    PetscCall(VecCopy(d2v, eig_[0]));
  }
  Vec x = eig_[0], ax = eig_[1], w = eig_[2], aw = eig_[3];
  double xx = 0.0, xw = 0.0, ww = 0.0;
  PetscCall(WeightedDot(x, x, &xx));
  if (!(xx > 0)) { // V'' was zero: start from the constant
    PetscCall(VecSet(x, 1.0));
    PetscCall(WeightedDot(x, x, &xx));
  }
  PetscCall(VecScale(x, 1.0 / std::sqrt(xx)));
  PetscCall(ApplyShiftedHessian(kappa, c, d2v, x, ax));
  PetscScalar d;
  PetscCall(VecDot(x, ax, &d));
  const double theta = PetscRealPart(d);
  *mu = theta;
  PetscCall(VecPointwiseMult(t_, x, ones_));
  PetscCall(VecWAXPY(z_, -theta, t_, ax)); // r = A x - theta W x
  PetscCall(KSPSolve(ksp_[1], z_, w));
  PetscCall(ApplyShiftedHessian(kappa, c, d2v, w, aw));
  PetscCall(VecDot(x, aw, &d));
  const double a12 = PetscRealPart(d);
  PetscCall(VecDot(w, aw, &d));
  const double a22 = PetscRealPart(d);
  PetscCall(WeightedDot(x, w, &xw));
  PetscCall(WeightedDot(w, w, &ww));
  // the smaller root of det([theta a12; a12 a22] - m [1 xw; xw ww]) = 0
  const double qa = ww - xw * xw, qb = -(theta * ww + a22 - 2 * a12 * xw),
               qc = theta * a22 - a12 * a12;
  if (!(qa > 1e-14 * ww)) PetscFunctionReturn(0); // w in span{x}: x is an eigenvector
  const double m = (-qb - std::sqrt(std::max(0.0, qb * qb - 4 * qa * qc))) / (2 * qa);
  const double c1 = a12 - m * xw, c2 = m - theta; // (theta - m) c1 + (a12 - m xw) c2 = 0
  if (!(std::abs(c1) + std::abs(c2) > 0) || !(m < theta)) PetscFunctionReturn(0);
  PetscCall(VecAXPBY(x, c2, c1, w)); // x = c1 x + c2 w, kept for the next stage
  *mu = m;
  PetscFunctionReturn(0);
}

PetscErrorCode ChSchurPreconditioner::WeightedDot(Vec a, Vec b, double *r) {
  PetscScalar d;
  PetscFunctionBeginUser;
  PetscCall(VecPointwiseMult(t_, a, ones_));
  PetscCall(VecDot(t_, b, &d));
  *r = PetscRealPart(d);
  PetscFunctionReturn(0);
}

PetscErrorCode ChSchurPreconditioner::Update(double shift, double mobility, double kappa, Vec d2v) {
  PetscFunctionBeginUser;
  PetscCheck(shift > 0 && mobility > 0 && kappa > 0, PetscObjectComm((PetscObject)lap_),
             PETSC_ERR_ARG_OUTOFRANGE,
             "The Hessian CH preconditioner needs shift, mobility and kappa > 0 (%g, %g, %g)",
             shift, mobility, kappa);
  PetscCall(PetscLogEventBegin(kEvents.ch_factor_make, 0, 0, 0, 0));
  // with definite_, beta >= -min V'' / kappa keeps the Hessian factor positive definite, so that
  // a stationary iteration of V-cycles converges on it; alpha = shift / (M kappa beta) then
  double min_d2v = 0.0;
  if (definite_ && d2v) PetscCall(VecMin(d2v, nullptr, &min_d2v));
  double beta_min = std::max(0.0, -min_d2v) / kappa;
  const double prod = shift / (mobility * kappa);
  if (spectral_ && definite_ && d2v) {
    // min V'' only bounds the pencil's smallest eigenvalue from below: near equilibrium that
    // bound shifts away the Hessian's near-null modes (the interfaces' translations), which P
    // must hold. The estimate of lambda_min(H, W) is made on H + kappa beta_s W, SPD with that
    // bound, preconditioned by the last stage's factor (at the first stage, or after new
    // operators, by a factor made with beta_s); beta then keeps the Bosch term sqrt(prod) above
    // -lambda_min / kappa (docs/theory.md 7.3, docs/performance.md "The bound on beta at the
    // longest steps").
    const double beta_s = std::max(std::sqrt(prod), beta_min);
    if (remake_ || !ksp_[1]) PetscCall(MakeHessianFactor(kappa, beta_s, d2v));
    double mu = 0.0;
    PetscCall(EstimateSmallestEigenvalue(kappa, kappa * beta_s, d2v, &mu));
    lambda_min_ = mu - kappa * beta_s;
    beta_min = std::max(0.0, -lambda_min_) / kappa + std::sqrt(prod);
  }
  const double alpha = prod / std::max(std::sqrt(prod), beta_min);
  if (remake_ || !factor_[0] || alpha > kReuse * alpha_ || alpha * kReuse < alpha_) {
    alpha_ = alpha;
    if (!factor_[0])
      PetscCall(MatDuplicate(stiff_, MAT_COPY_VALUES, &factor_[0]));
    else
      PetscCall(MatCopy(stiff_, factor_[0], SAME_NONZERO_PATTERN));
    PetscCall(VecAXPBY(t_, alpha_, 0.0, ones_));
    PetscCall(MatDiagonalSet(factor_[0], t_, ADD_VALUES));
    PetscCall(MakeKsp(0, "ch_shifted_lap_"));
  }
  // alpha beta = shift / (M kappa) exactly, whichever alpha is kept, unless that beta would make
  // the Hessian factor indefinite (definite_)
  beta_ = std::max(prod / alpha_, beta_min);
  mobility_ = mobility;
  PetscCall(MakeHessianFactor(kappa, beta_, d2v));
  shift_ = shift;
  remake_ = false;
  PetscCall(PetscLogEventEnd(kEvents.ch_factor_make, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

// y = (H + kappa beta W)^-1 W (K + alpha W)^-1 W x0 / M on x0, the W-mean-free part of x; the
// W-mean of x goes through as J^-1 does (1^T W J = shift 1^T W), since (K + alpha W)^-1 would
// multiply it by 1 / alpha. The inner solves are not exact: one constant at the end restores
// sum_i w_i y_i = sum_i w_i x_i / shift, so that GMRES never moves the total composition.
PetscErrorCode ChSchurPreconditioner::Apply(Vec x, Vec y) {
  PetscScalar sx, sy;
  PetscFunctionBeginUser;
  PetscCheck(shift_ > 0, PetscObjectComm((PetscObject)x), PETSC_ERR_ORDER,
             "The CH preconditioner is applied before it was made");
  PetscCall(PetscLogEventBegin(kEvents.ch_factor_apply, 0, 0, 0, 0));
  PetscCall(VecDot(x, ones_, &sx));
  PetscCall(VecPointwiseMult(t_, ones_, x));
  PetscCall(VecAXPY(t_, -sx / total_weight_, ones_)); // W x0: sum zero
  PetscCall(KSPSolve(ksp_[0], t_, z_));
  PetscCall(VecPointwiseMult(t_, z_, ones_));
  PetscCall(KSPSolve(ksp_[1], t_, y));
  PetscCall(VecScale(y, 1.0 / mobility_));
  PetscCall(VecDot(y, ones_, &sy));
  PetscCall(VecShift(y, (sx / shift_ - sy) / total_weight_));
  PetscCall(PetscLogEventEnd(kEvents.ch_factor_apply, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode ChSchurPreconditioner::View(PetscViewer viewer) const {
  PetscFunctionBeginUser;
  PetscCall(PetscViewerASCIIPrintf(
      viewer,
      "Hessian CH preconditioner M (K + alpha W) W^-1 (H + kappa beta W): alpha %g, beta %g, "
      "shifted Laplacian made %" PetscInt_FMT " times, Hessian factor %" PetscInt_FMT " times\n",
      alpha_, beta_, made_[0], made_[1]));
  if (spectral_ && eig_)
    PetscCall(PetscViewerASCIIPrintf(viewer, "beta from lambda_min(H, W), last estimated %g\n",
                                     lambda_min_));
  if (use_hierarchy_)
    PetscCall(PetscViewerASCIIPrintf(viewer,
                                     "both factors on one multigrid hierarchy of K, %" PetscInt_FMT
                                     " levels, made with the operators\n",
                                     hierarchy_.Levels()));
  PetscCall(PetscViewerASCIIPushTab(viewer));
  for (int k = 0; k < 2; ++k)
    if (ksp_[k]) PetscCall(KSPView(ksp_[k], viewer));
  PetscCall(PetscViewerASCIIPopTab(viewer));
  PetscFunctionReturn(0);
}

} // namespace spamguv
