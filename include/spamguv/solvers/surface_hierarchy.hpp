// A multigrid hierarchy of the surface Laplacian, made once per operator and shared by every
// matrix K + W D (D >= 0 diagonal) on its pattern: BoomerAMG coarsens K itself (the long-step end,
// where every connection is strong) and its interpolations serve PCMG with Galerkin coarse
// operators, so that a new shift or a new V'' costs one product P^T A P per level instead of a
// new coarsening (docs/theory.md 7.3).
#pragma once

#include <petscksp.h>

#include <vector>

namespace spamguv {

class SurfaceHierarchy {
public:
  SurfaceHierarchy() = default;
  SurfaceHierarchy(const SurfaceHierarchy &) = delete;
  SurfaceHierarchy &operator=(const SurfaceHierarchy &) = delete;
  ~SurfaceHierarchy();

  /// Coarsens stiff (K = -W L, symmetric positive semi-definite) with the surface multigrid's
  /// settings (options/defaults/surface-amg.opts, prefix ch_hierarchy_) and keeps the
  /// interpolations.
  PetscErrorCode Build(Mat stiff);
  /// Makes pc a V-cycle of PCMG on these levels, its coarse operators P^T A P of pc's Pmat.
  PetscErrorCode Configure(PC pc) const;
  PetscInt Levels() const { return (PetscInt)interp_.size() + 1; }

private:
  std::vector<Mat> interp_;   // interp_[l - 1]: level l - 1 to level l (0 the coarsest)
  std::vector<Mat> restrict_; // their transposes, so that restriction is a product by rows
  bool built_ = false;
};

} // namespace spamguv
