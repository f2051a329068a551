// What a Cahn-Hilliard Newton preconditioner offers the TS's PCSHELL (docs/theory.md 7.3): the
// operators (L and the particle weights), a set-up for each stage's shift and V*'', and an
// apply. The factored, Hessian and exact mixed preconditioners implement it; the composition
// problem holds the one -comp_ch_pc names.
#pragma once

#include <petscksp.h>

namespace spamguv {

class ChNewtonPreconditioner {
public:
  virtual ~ChNewtonPreconditioner() = default;
  /// lap: L (referenced); weights: w_i with W L symmetric (nullptr: all 1). New operators make
  /// P again at the next Update.
  virtual PetscErrorCode SetOperators(Mat lap, Vec weights) = 0;
  /// Makes P for the stage Jacobian J = shift I - M L (diag(d2v) - kappa L) (d2v: V*'' at the
  /// linearisation point, or the IMEX part's S; nullptr: 0).
  virtual PetscErrorCode Update(double shift, double mobility, double kappa, Vec d2v) = 0;
  /// y = P^-1 x.
  virtual PetscErrorCode Apply(Vec x, Vec y) = 0;
  virtual PetscErrorCode View(PetscViewer viewer) const = 0;
  /// What P is, for the PCSHELL's name.
  virtual const char *Name() const = 0;
};

} // namespace spamguv
