#include "spamguv/solvers/ch_preconditioner.hpp"

#include "spamguv/core/common.hpp"
#include "spamguv/core/option_defaults.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace spamguv {

ChFactorPreconditioner::~ChFactorPreconditioner() {
  for (int k = 0; k < 2; ++k) {
    MatDestroy(&factor_[k]);
    KSPDestroy(&ksp_[k]);
    VecDestroy(&s_[k]);
  }
  VecDestroy(&t_);
  VecDestroy(&z_);
  VecDestroy(&snew_[0]);
  VecDestroy(&snew_[1]);
}

PetscErrorCode ChFactorPreconditioner::SetOperators(Mat lap, Vec weights) {
  PetscFunctionBeginUser;
  if (lap != lap_) { // a new pattern
    for (int k = 0; k < 2; ++k) {
      PetscCall(MatDestroy(&factor_[k]));
      PetscCall(KSPDestroy(&ksp_[k]));
    }
    if (!t_) {
      PetscCall(MatCreateVecs(lap, &t_, &z_));
      for (int k = 0; k < 2; ++k) {
        PetscCall(VecDuplicate(t_, &s_[k]));
        PetscCall(VecDuplicate(t_, &snew_[k]));
      }
    }
  }
  lap_ = lap;
  w_ = weights;
  PetscCall(MatNorm(lap, NORM_INFINITY, &lap_norm_));
  if (w_) {
    PetscScalar s;
    PetscCall(VecSum(w_, &s));
    total_weight_ = PetscRealPart(s);
  } else {
    PetscInt n;
    PetscCall(MatGetSize(lap, &n, nullptr));
    total_weight_ = (double)n;
  }
  remake_ = true; // made again at the next Update
  PetscFunctionReturn(0);
}

PetscErrorCode SetSurfaceMultigrid(PC pc) {
  PetscFunctionBeginUser;
#if defined(PETSC_HAVE_HYPRE)
  PetscCall(PCSetType(pc, PCHYPRE));
  PetscCall(PCHYPRESetType(pc, "boomeramg"));
#else
  PetscCall(PCSetType(pc, PCGAMG));
#endif
  PetscFunctionReturn(0);
}

PetscErrorCode KSPSetUpWithDefaults(KSP ksp, const char *name, bool from_options) {
  return KSPSetUpWithDefaults(ksp, {name}, from_options);
}

PetscErrorCode KSPSetUpWithDefaults(KSP ksp, std::initializer_list<const char *> names,
                                    bool from_options) {
  const char *prefix;
  PushedOptions pushed;
  PetscFunctionBeginUser;
  PetscCall(KSPGetOptionsPrefix(ksp, &prefix));
  for (const char *name : names)
    PetscCall(PushOptionDefaults(PetscObjectComm((PetscObject)ksp), name, prefix, &pushed));
  if (from_options) PetscCall(KSPSetFromOptions(ksp));
  PetscCall(KSPSetUp(ksp));
  PetscCall(PopOptionDefaults(&pushed));
  PetscFunctionReturn(0);
}

// F_k = W S_k^-1 + A with A = -W L: symmetric positive definite when W L is symmetric (the
// cotangent Laplacian). Its Jacobi-scaled form I - S_k L has its eigenvalues in
// [1, 1 + max s_k ||L||_inf] (Gershgorin). The factor gets ILU (additive Schwarz on more than one
// rank; options/defaults/ch-factor-large.opts and ch-factor-small.opts), and one AMG V-cycle
// instead when that bound is above amg_above_ (default inf: one V-cycle cost 4-5 ILU applies here
// at N >= 1.6e5 and did not save as many GMRES iterations; docs/theory.md 7.3).
PetscErrorCode ChFactorPreconditioner::MakeFactor(int k) {
  PetscReal smax;
  PetscFunctionBeginUser;
  if (!factor_[k])
    PetscCall(MatDuplicate(lap_, MAT_COPY_VALUES, &factor_[k]));
  else
    PetscCall(MatCopy(lap_, factor_[k], SAME_NONZERO_PATTERN));
  PetscCall(MatScale(factor_[k], -1.0));
  if (w_) PetscCall(MatDiagonalScale(factor_[k], w_, nullptr));
  if (w_)
    PetscCall(VecCopy(w_, t_));
  else
    PetscCall(VecSet(t_, 1.0));
  PetscCall(VecPointwiseDivide(t_, t_, s_[k])); // W S_k^-1
  PetscCall(MatDiagonalSet(factor_[k], t_, ADD_VALUES));
  PetscCall(VecMax(s_[k], nullptr, &smax));
  const bool amg = smax * lap_norm_ > amg_above_;
  if (ksp_[k] && amg != amg_[k]) PetscCall(KSPDestroy(&ksp_[k]));
  // the factor's solver: its options prefix and its defaults file in options/defaults/
  const char *prefix = amg ? "ch_factor_" : k == 0 ? "ch_factor_large_" : "ch_factor_small_";
  const char *defaults = amg ? "surface-amg" : k == 0 ? "ch-factor-large" : "ch-factor-small";
  const bool fresh = !ksp_[k];
  if (fresh) {
    PC pc;
    PetscCall(KSPCreate(PetscObjectComm((PetscObject)lap_), &ksp_[k]));
    PetscCall(KSPSetOptionsPrefix(ksp_[k], prefix));
    PetscCall(KSPSetType(ksp_[k], KSPPREONLY));
    PetscCall(KSPGetPC(ksp_[k], &pc));
    PetscMPIInt size;
    PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)lap_), &size));
    if (amg)
      PetscCall(SetSurfaceMultigrid(pc));
    else
      PetscCall(PCSetType(pc, size > 1 ? PCASM : PCILU));
    amg_[k] = amg;
  }
  PetscCall(KSPSetOperators(ksp_[k], factor_[k], factor_[k]));
  PetscCall(KSPSetUpWithDefaults(ksp_[k], defaults, fresh));
  ++made_[k];
  PetscFunctionReturn(0);
}

// The roots of particle i solve s0 s1 = M kappa / shift, s0 + s1 = max(2 sqrt(s0 s1), M V''_i /
// shift): P is then the Jacobian itself wherever V'' is locally constant (fewer GMRES iterations
// than the roots of the mean of V'' on every case measured; docs/theory.md 7.3). Both factors are
// kept while their roots stay, in the root mean square of log(s / s_made), within a factor
// kReuse of those they were made for: P^-1 J then stays within that factor of its bounds, and
// the BDF shift, which changes at every step, does not make new factors at every step.
PetscErrorCode ChFactorPreconditioner::Update(double shift, double mobility, double kappa,
                                              Vec d2v) {
  PetscInt nl;
  PetscFunctionBeginUser;
  const double prod = mobility * kappa / shift, root = std::sqrt(prod);
  PetscCall(VecGetLocalSize(t_, &nl));
  double spread = 0.0, drift[2] = {0.0, 0.0};
  {
    const PetscScalar *d = nullptr, *old0, *old1;
    PetscScalar *a0, *a1;
    if (d2v) PetscCall(VecGetArrayRead(d2v, &d));
    PetscCall(VecGetArray(snew_[0], &a0));
    PetscCall(VecGetArray(snew_[1], &a1));
    PetscCall(VecGetArrayRead(s_[0], &old0));
    PetscCall(VecGetArrayRead(s_[1], &old1));
    for (PetscInt i = 0; i < nl; ++i) {
      const double di = d ? PetscRealPart(d[i]) : 0.0;
      const double sum = std::max(2.0 * root, mobility * di / shift), disc = sum * sum - 4.0 * prod;
      a0[i] = disc <= 1e-12 * sum * sum ? root : 0.5 * (sum + std::sqrt(disc));
      a1[i] = prod / PetscRealPart(a0[i]); // the small root without cancellation
      spread = std::max(spread, std::log(PetscRealPart(a0[i]) / PetscRealPart(a1[i])));
      if (!remake_) {
        const double l0 = std::log(PetscRealPart(a0[i]) / PetscRealPart(old0[i])),
                     l1 = std::log(PetscRealPart(a1[i]) / PetscRealPart(old1[i]));
        drift[0] += l0 * l0;
        drift[1] += l1 * l1;
      }
    }
    PetscCall(VecRestoreArrayRead(s_[1], &old1));
    PetscCall(VecRestoreArrayRead(s_[0], &old0));
    PetscCall(VecRestoreArray(snew_[1], &a1));
    PetscCall(VecRestoreArray(snew_[0], &a0));
    if (d) PetscCall(VecRestoreArrayRead(d2v, &d));
  }
  const MPI_Comm comm = PetscObjectComm((PetscObject)t_);
  double all[3], mine[3] = {drift[0], drift[1], spread};
  PetscCallMPI(MPIU_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_SUM, comm));
  PetscCallMPI(MPIU_Allreduce(&mine[2], &all[2], 1, MPI_DOUBLE, MPI_MAX, comm));
  PetscInt n;
  PetscCall(VecGetSize(t_, &n));
  const bool single = all[2] < 1e-6; // every particle at the double root: one factor
  shift_ = shift;
  // both factors together: P's roots stay a pair (s0 s1 = M kappa / shift at the shift made for)
  const bool keep = factor_[0] && (single || factor_[1]) && !remake_ && single == single_ &&
                    std::sqrt(all[0] / n) < std::log(kReuse) &&
                    std::sqrt(all[1] / n) < std::log(kReuse);
  for (int k = 0; k < (single ? 1 : 2) && !keep; ++k) {
    PetscCall(PetscLogEventBegin(kEvents.ch_factor_make, 0, 0, 0, 0));
    PetscCall(VecCopy(snew_[k], s_[k]));
    PetscCall(MakeFactor(k));
    PetscCall(PetscLogEventEnd(kEvents.ch_factor_make, 0, 0, 0, 0));
  }
  if (single) PetscCall(VecCopy(s_[0], s_[1]));
  single_ = single;
  remake_ = false;
  PetscFunctionReturn(0);
}

// y = P^-1 x = shift^-1 (I - S1 L)^-1 (I - L S0)^-1 x through the symmetric factors:
//   (I - L S0) u = x   <=>  (W S0^-1 + A)(S0 u) = W x,
//   (I - S1 L) y = u   <=>  (W S1^-1 + A) y = W S1^-1 u.
// One V-cycle (or ILU) is not an exact solve; one constant at the end restores the sum
// sum_i w_i y_i = sum_i w_i x_i / shift of J^-1 x, so that GMRES never moves the total composition.
PetscErrorCode ChFactorPreconditioner::Apply(Vec x, Vec y) {
  PetscScalar sx, sy;
  PetscFunctionBeginUser;
  PetscCheck(shift_ > 0, PetscObjectComm((PetscObject)x), PETSC_ERR_ORDER,
             "The CH preconditioner is applied before it was made");
  PetscCall(PetscLogEventBegin(kEvents.ch_factor_apply, 0, 0, 0, 0));
  PetscCall(WeightedSum(x, w_, &sx));
  if (w_)
    PetscCall(VecPointwiseMult(t_, w_, x));
  else
    PetscCall(VecCopy(x, t_));
  PetscCall(KSPSolve(ksp_[0], t_, z_));
  PetscCall(VecPointwiseDivide(z_, z_, s_[0])); // u
  PetscCall(VecPointwiseDivide(t_, z_, s_[1]));
  if (w_) PetscCall(VecPointwiseMult(t_, t_, w_));
  PetscCall(KSPSolve(ksp_[single_ ? 0 : 1], t_, y));
  PetscCall(VecScale(y, 1.0 / shift_));
  PetscCall(WeightedSum(y, w_, &sy));
  PetscCall(VecShift(y, (sx / shift_ - sy) / total_weight_));
  PetscCall(PetscLogEventEnd(kEvents.ch_factor_apply, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode ChFactorPreconditioner::View(PetscViewer viewer) const {
  PetscFunctionBeginUser;
  PetscCall(PetscViewerASCIIPrintf(viewer,
                                   "factored CH preconditioner shift (I - L S0)(I - S1 L): %s, "
                                   "factors made %" PetscInt_FMT " and %" PetscInt_FMT " times\n",
                                   single_ ? "one factor (s0 = s1)" : "two factors", made_[0],
                                   made_[1]));
  PetscCall(PetscViewerASCIIPushTab(viewer));
  for (int k = 0; k < 2; ++k)
    if (ksp_[k]) PetscCall(KSPView(ksp_[k], viewer));
  PetscCall(PetscViewerASCIIPopTab(viewer));
  PetscFunctionReturn(0);
}

} // namespace spamguv
