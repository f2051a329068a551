// Shared types, PETSc version shims and small helpers used by every component.
#pragma once

#include <Eigen/Dense>
#include <petsc.h>

#include <cstdint>
#include <string>
#include <vector>

#ifndef PETSC_SUCCESS
#define PETSC_SUCCESS 0
#endif

namespace spamguv {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// Unit system used throughout (see docs/theory.md):
/// length um, time us, mass m_u = one SPAM particle mass.

/// Register the package's log events and stages once per run.
PetscErrorCode RegisterLogEvents();

/// sum_i w_i x_i over the ranks (w nullptr: all w_i = 1).
PetscErrorCode WeightedSum(Vec x, Vec w, PetscScalar *s);

/// min_i x_i and max_i x_i over the ranks, in one reduction (NaN entries are skipped: test
/// finiteness with VecNorm).
PetscErrorCode VecRange(Vec x, PetscReal *lo, PetscReal *hi);

/// The source revision of this build (git describe, "-dirty" with uncommitted changes), read
/// at build time.
const char *Revision();

struct LogEvents {
  PetscLogEvent geometry, anneal, ghosts, neighbours, assemble, curvature, study, output,
      checkpoint;
  PetscLogEvent membrane_step, membrane_forces, refill, coupled, triangulate;
  PetscLogEvent ch_factor_make, ch_factor_apply; // the CH preconditioner's factors: made, applied
};
extern LogEvents kEvents;

/// Deterministic counter-based random numbers: the value for (seed, stream, index) does not depend
/// on the number of ranks or on the order of evaluation.
std::uint64_t Hash64(std::uint64_t seed, std::uint64_t stream, std::uint64_t index);
/// Uniform number in [0, 1) from Hash64.
double Uniform01(std::uint64_t seed, std::uint64_t stream, std::uint64_t index);

/// Reads an enum option by name from a string table; an unknown name fails listing the known ones.
PetscErrorCode OptionsEnumByName(PetscOptionItems *PetscOptionsObject, const char opt[],
                                 const char text[], const std::vector<std::string> &names,
                                 int *value, PetscBool *set);
/// PetscOptionsBool that fails on a value other than true or false (or 1, 0, yes, no, on, off, in
/// any case; none means true), naming the option, where PETSc's own message does not.
PetscErrorCode OptionsBoolChecked(PetscOptionItems *PetscOptionsObject, const char opt[],
                                  const char text[], PetscBool current, PetscBool *value,
                                  PetscBool *set);

} // namespace spamguv
