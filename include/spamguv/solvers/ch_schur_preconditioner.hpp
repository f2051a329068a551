// The Cahn-Hilliard Newton preconditioner built on the Hessian (docs/theory.md 7.3). With
// K = -W L and the stage Jacobian J = shift I + M W^-1 K W^-1 H, H = W D + kappa K
// (D = diag(V'')), it approximates W J by
//   P = M (K + alpha W) W^-1 (H + kappa beta W),  alpha beta = shift / (M kappa),
// the Bosch-Kay-Stoll-Wathen Schur-complement factorisation with V'' kept in the second factor.
// P - W J = M kappa (alpha + beta) K + M alpha W D, so P is exact both where shift dominates
// (alpha large) and where the Hessian does (alpha -> 0, the long steps of coarsening).
#pragma once

#include "spamguv/solvers/ch_newton_pc.hpp"
#include "spamguv/solvers/surface_hierarchy.hpp"

#include <petscksp.h>

namespace spamguv {

class ChSchurPreconditioner : public ChNewtonPreconditioner {
public:
  /// definite: beta >= -min V'' / kappa, so that the Hessian factor is positive definite;
  /// hierarchy: both factors by PCMG on one hierarchy of K (SurfaceHierarchy) instead of an AMG
  /// V-cycle and ILU; spectral (with definite): beta >= -lambda_min(H, W) / kappa + the Bosch
  /// term, lambda_min estimated at every Update, instead of -min V'' / kappa
  explicit ChSchurPreconditioner(bool definite = false, bool hierarchy = false,
                                 bool spectral = false)
      : definite_(definite), use_hierarchy_(hierarchy), spectral_(spectral) {}
  ChSchurPreconditioner(const ChSchurPreconditioner &) = delete;
  ChSchurPreconditioner &operator=(const ChSchurPreconditioner &) = delete;
  ~ChSchurPreconditioner() override;

  /// lap: L (referenced); weights: w_i with W L symmetric (nullptr: all 1). New operators make
  /// both factors again at the next Update.
  PetscErrorCode SetOperators(Mat lap, Vec weights) override;
  /// Makes P for this shift and d2v (V'' at the linearisation point; nullptr: 0). The shifted
  /// Laplacian K + alpha W is kept while alpha stays within a factor kReuse of the one it was
  /// made for (beta then absorbs the change, so that alpha beta is exact); H + kappa beta W is
  /// made at every call.
  PetscErrorCode Update(double shift, double mobility, double kappa, Vec d2v) override;
  /// y = P^-1 W x on the W-mean-free part of x, plus the W-mean of x / shift (as J^-1 x has).
  PetscErrorCode Apply(Vec x, Vec y) override;

  PetscErrorCode View(PetscViewer viewer) const override;
  const char *Name() const override { return "M (K + alpha W) W^-1 (H + kappa beta W)"; }
  /// The last estimate of lambda_min(H, W) (spectral; 0 before the first)
  double LambdaMin() const { return lambda_min_; }

private:
  PetscErrorCode MakeKsp(int k, const char *prefix);
  PetscErrorCode MakeHessianFactor(double kappa, double beta, Vec d2v);
  PetscErrorCode EstimateSmallestEigenvalue(double kappa, double c, Vec d2v, double *mu);
  PetscErrorCode ShiftedHessianDiagonal(double c, Vec d2v);
  PetscErrorCode ApplyShiftedHessian(double kappa, double c, Vec d2v, Vec x, Vec y);
  PetscErrorCode WeightedDot(Vec a, Vec b, double *r);

  Mat lap_ = nullptr;                   // L (not owned)
  Vec w_ = nullptr;                     // weights (not owned; nullptr: all 1)
  Vec ones_ = nullptr;                  // w, or all 1
  double total_weight_ = 0.0;           // sum_i w_i
  Mat stiff_ = nullptr;                 // K = -W L
  Mat factor_[2] = {nullptr, nullptr};  // K + alpha W, kappa K + W (D + kappa beta)
  KSP ksp_[2] = {nullptr, nullptr};     // an approximate solve of each
  Vec t_ = nullptr, z_ = nullptr;       // work
  double alpha_ = 0.0;                  // the alpha factor_[0] was made for (0: not made)
  double beta_ = 0.0, mobility_ = 1.0;  // of the last Update
  bool definite_ = false;               // keep beta >= -min V'' / kappa
  double shift_ = 0.0;                  // the shift in use (0: P not made yet)
  static constexpr double kReuse = 1.5; // K + alpha W kept while alpha stays within this factor
  bool remake_ = true;                  // the operators changed since the factors were made
  PetscInt made_[2] = {0, 0};           // how often each factor was made (for View)
  bool use_hierarchy_ = false;          // both factors: PCMG on hierarchy_
  SurfaceHierarchy hierarchy_;          // of K, made again with the operators
  bool spectral_ = false;               // beta from lambda_min(H, W) instead of min V''
  double lambda_min_ = 0.0;             // its last estimate
  Vec *eig_ = nullptr;                  // x, A x, w, A w of EstimateSmallestEigenvalue
};

} // namespace spamguv
