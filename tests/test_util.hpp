// Helpers shared by the tests: build small vesicles in code, evaluate fields, read matrices.
#pragma once

#include "spamguv/operators/operators.hpp"

#include <functional>
#include <gtest/gtest.h>

namespace spamguv::test {

/// Runs f with PETSc errors returned rather than printed; gives the error code.
inline PetscErrorCode Quietly(const std::function<PetscErrorCode()> &f) {
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  const PetscErrorCode ierr = f();
  PetscPopErrorHandler();
  return ierr;
}

/// Fills a field from a function of position.
inline PetscErrorCode FillField(const ParticleSet &ps, Vec v,
                                const std::function<double(const Vec3 &)> &f) {
  PetscScalar *a;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(v, &a));
  for (PetscInt i = 0; i < ps.owned(); ++i)
    a[i] = f(ps.pos()[i]);
  PetscCall(VecRestoreArray(v, &a));
  PetscFunctionReturn(0);
}

/// A sphere of radius 12.6 um with the given particle count, density and anneal preset.
inline GeometryParams Sphere(PetscInt n, double rho_star, Surface surface = Surface::Smooth,
                             PetscInt steps = 400) {
  GeometryParams g;
  g.n_particles = n;
  g.rho_star = rho_star;
  g.surface = surface;
  g.anneal_steps = surface == Surface::Raw ? 0 : steps;
  g.constraint_tol = surface == Surface::Rough ? 0.05 : 1e-9;
  return g;
}

inline double SigmaFor(const GeometryParams &g) {
  return std::sqrt(g.rho_star * g.Area() / g.ParticleCount(1.0));
}

} // namespace spamguv::test
