// Input validation helpers: every failure names the option, its value and the allowed range.
#pragma once

#include <petsc.h>

namespace spamguv {

/// Fails unless value > lo (or >= lo when inclusive) and value < hi (or <= hi when inclusive).
PetscErrorCode CheckRange(MPI_Comm comm, const char opt[], double value, double lo, double hi,
                          bool lo_inclusive, bool hi_inclusive, const char unit[]);
/// Fails unless value > 0.
PetscErrorCode CheckPositive(MPI_Comm comm, const char opt[], double value, const char unit[]);
/// Fails unless lo <= value <= hi for integers.
PetscErrorCode CheckIntRange(MPI_Comm comm, const char opt[], PetscInt value, PetscInt lo,
                             PetscInt hi);

} // namespace spamguv
