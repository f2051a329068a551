// The Cahn-Hilliard Newton preconditioner (after Bosch, Kay, Stoll and Wathen's Schur-complement
// approximation; docs/theory.md 7.3). The Jacobian of a stage, J = shift I - M L (D - kappa L)
// with D = diag(V''), is approximated by
//   P = shift (I - L S0)(I - S1 L),  s0_i s1_i = b = M kappa / shift,
//   s0_i + s1_i = max(2 sqrt(b), M V''_i / shift),
// which is J itself where V'' is constant. Each factor is solved through W S_k^-1 + A (A = -W L;
// symmetric positive definite for the cotangent Laplacian, where W L is symmetric) by ILU, or by
// one algebraic multigrid V-cycle when it is far from its diagonal (-ch_factor_amg_above).
#pragma once

#include "spamguv/solvers/ch_newton_pc.hpp"

#include <petscksp.h>

#include <cmath>
#include <initializer_list>
#include <string>

namespace spamguv {

/// Makes pc one BoomerAMG V-cycle (GAMG without hypre); its settings for surface Laplacians are
/// options/defaults/surface-amg.opts.
PetscErrorCode SetSurfaceMultigrid(PC pc);
/// KSPSetUp of ksp, after KSPSetFromOptions when from_options, with the options of
/// options/defaults/NAME.opts under the KSP's prefix for those the user did not give. They are
/// pushed for the set-up too, where additive Schwarz and block Jacobi make their blocks' solvers.
PetscErrorCode KSPSetUpWithDefaults(KSP ksp, const char *name, bool from_options);
/// The same with the options of several files, the first file's where two set one option.
PetscErrorCode KSPSetUpWithDefaults(KSP ksp, std::initializer_list<const char *> names,
                                    bool from_options);

class ChFactorPreconditioner : public ChNewtonPreconditioner {
public:
  ChFactorPreconditioner() = default;
  ChFactorPreconditioner(const ChFactorPreconditioner &) = delete;
  ChFactorPreconditioner &operator=(const ChFactorPreconditioner &) = delete;
  ~ChFactorPreconditioner() override;

  /// lap: L (referenced); weights: w_i of mean 1 with W L symmetric (nullptr: all 1). A call
  /// with new operators makes P again at the next Update.
  PetscErrorCode SetOperators(Mat lap, Vec weights) override;
  /// Makes P for this shift (1/dt scaled by the scheme) and d2v (V'' at the linearisation point;
  /// the IMEX implicit part's S; nullptr: 0). The factors are kept while their roots stay within
  /// a factor 1.5 of those they were made for.
  PetscErrorCode Update(double shift, double mobility, double kappa, Vec d2v) override;
  /// y = P^-1 x, with sum_i w_i y_i = sum_i w_i x_i / shift exactly (as for J^-1 when 1^T W L = 0).
  PetscErrorCode Apply(Vec x, Vec y) override;
  PetscErrorCode View(PetscViewer viewer) const override;
  const char *Name() const override { return "shift (I - L S0)(I - S1 L)"; }

  /// Factors whose Gershgorin bound max s ||L||_inf is above c get one AMG V-cycle, not ILU
  void set_amg_above(double c) { amg_above_ = c; }

private:
  PetscErrorCode MakeFactor(int k);

  Mat lap_ = nullptr;                   // L (not owned)
  Vec w_ = nullptr;                     // weights (not owned; nullptr: all 1)
  double total_weight_ = 0.0;           // sum_i w_i
  Mat factor_[2] = {nullptr, nullptr};  // W S_k^-1 + A
  KSP ksp_[2] = {nullptr, nullptr};     // one V-cycle on each
  Vec t_ = nullptr, z_ = nullptr;       // work
  Vec s_[2] = {nullptr, nullptr};       // the roots the factors were made for
  Vec snew_[2] = {nullptr, nullptr};    // the roots of the current Update
  double shift_ = 0.0;                  // the shift in use (0: P not made yet)
  static constexpr double kReuse = 1.5; // factors kept while their roots stay within this factor
  bool remake_ = true;                  // the operators changed since the factors were made
  PetscReal lap_norm_ = 0.0;            // ||L||_inf
  double amg_above_ = INFINITY;         // factors with max s ||L||_inf above this get multigrid
  bool amg_[2] = {false, false};        // the kind of solver ksp_[k] is
  bool single_ = false;                 // s0 = s1 everywhere: one factor
  PetscInt made_[2] = {0, 0};           // how often each factor was made (for View)
};

} // namespace spamguv
