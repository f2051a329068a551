// The implicit part K of the IMEX formulation of the composition dynamics (docs/theory.md 7.3):
//   CH: K = M* L (S - kappa L),    LG: K = -Gamma* (S - kappa L),
// with the constant stabilisation S (the stabilised split), or with diag(V*'') at the start of
// each step in place of S (the linearised split). The model adds the explicit remainder R - K phi.
#pragma once

#include <petscmat.h>

namespace spamguv {

class ImexImplicitPart {
public:
  ImexImplicitPart() = default;
  ImexImplicitPart(const ImexImplicitPart &) = delete;
  ImexImplicitPart &operator=(const ImexImplicitPart &) = delete;
  ~ImexImplicitPart();

  /// conserved: CH (K from L^2) or LG (from L); rate: M* [um^4/us] or Gamma* [um^2/us]; kappa:
  /// the gradient coefficient; stab: the constant S (0 under the linearised split). Takes effect
  /// when K is next made.
  void Configure(bool conserved, double rate, double kappa, double stab);
  /// K for the Laplacian lap, made on its first use (or after Forget)
  PetscErrorCode Matrix(Mat lap, Mat *k);
  /// K, or nullptr before Matrix
  Mat matrix() const { return k_; }
  /// lap has new values in its pattern: K follows them (the linearised split's V*'' is added
  /// again by the next Relinearise). Nothing to do before K is made.
  PetscErrorCode Refill(Mat lap);
  /// lap has a new pattern: every matrix is made again at its next use
  PetscErrorCode Forget();
  /// The linearised split: K's V*'' becomes d2v (K is updated by the change since the last call,
  /// which any K allows: the IFunction and the RHS share it). work: a vector of d2v's layout.
  PetscErrorCode Relinearise(Mat lap, Vec d2v, Vec work);

private:
  PetscErrorCode Scale(Mat lap); // k_ from L (or L^2) in place: the stabilised operator

  bool conserved_ = true;
  double rate_ = 0.0, kappa_ = 0.0, stab_ = 0.0;
  Mat k_ = nullptr;        // K
  Vec d_ = nullptr;        // the V*'' now in K (linearised split)
  Mat lap_k_ = nullptr;    // L in K's pattern (linearised split, CH)
  Mat ld_ = nullptr;       // work: L diag(change of V*''), in K's pattern
  bool lap_fresh_ = false; // lap_k_ holds L's current values
};

} // namespace spamguv
