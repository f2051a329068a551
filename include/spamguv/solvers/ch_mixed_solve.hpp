// The exact CH Newton solve through the sparse (phi, mu) block system (docs/theory.md 7.3): rows
// 2i (phi) and 2i+1 (mu) of particle i hold
//   shift dphi - M* L dmu = r,   dmu - B dphi = 0,   B = diag(V*'') - kappa L,
// whose Schur complement is J = shift I - M* L B, so one LU solve gives J^-1 r exactly, with blocks
// of L's stencil instead of the wider one of L B. A reference, not a scalable solver.
#pragma once

#include "spamguv/solvers/ch_newton_pc.hpp"

namespace spamguv {

class ChMixedSolve : public ChNewtonPreconditioner {
public:
  ChMixedSolve() = default;
  ChMixedSolve(const ChMixedSolve &) = delete;
  ChMixedSolve &operator=(const ChMixedSolve &) = delete;
  ~ChMixedSolve() override;

  PetscErrorCode SetOperators(Mat lap, Vec weights) override;
  PetscErrorCode Update(double shift, double mobility, double kappa, Vec d2v) override;
  PetscErrorCode Apply(Vec x, Vec y) override;
  PetscErrorCode View(PetscViewer viewer) const override;
  const char *Name() const override { return "exact (phi, mu) block solve"; }

private:
  PetscErrorCode Assemble(double shift, double mobility, double kappa, Vec d2v);

  Mat lap_ = nullptr;                           // L (not owned)
  Mat mixed_ = nullptr;                         // the block system, (phi, mu) interleaved
  KSP ksp_ = nullptr;                           // its LU
  Vec block_x_ = nullptr, block_rhs_ = nullptr; // solution and right-hand side of the system
  PetscInt factorisations_ = 0;                 // for View
};

} // namespace spamguv
