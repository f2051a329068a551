#include "spamguv/core/checks.hpp"

#include <cmath>
#include <string>

namespace spamguv {

static std::string Bound(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  char buf[64];
  snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

PetscErrorCode CheckRange(MPI_Comm comm, const char opt[], double value, double lo, double hi,
                          bool lo_inclusive, bool hi_inclusive, const char unit[]) {
  PetscFunctionBeginUser;
  const bool ok_lo = lo_inclusive ? value >= lo : value > lo;
  const bool ok_hi = hi_inclusive ? value <= hi : value < hi;
  PetscCheck(std::isfinite(value) && ok_lo && ok_hi, comm, PETSC_ERR_USER_INPUT,
             "Option %s = %s is out of range: allowed %s%s, %s%s %s", opt, Bound(value).c_str(),
             lo_inclusive ? "[" : "(", Bound(lo).c_str(), Bound(hi).c_str(),
             hi_inclusive ? "]" : ")", unit);
  PetscFunctionReturn(0);
}

PetscErrorCode CheckPositive(MPI_Comm comm, const char opt[], double value, const char unit[]) {
  return CheckRange(comm, opt, value, 0.0, INFINITY, false, false, unit);
}

PetscErrorCode CheckIntRange(MPI_Comm comm, const char opt[], PetscInt value, PetscInt lo,
                             PetscInt hi) {
  PetscFunctionBeginUser;
  PetscCheck(value >= lo && value <= hi, comm, PETSC_ERR_USER_INPUT,
             "Option %s = %" PetscInt_FMT " is out of range: allowed [%" PetscInt_FMT
             ", %" PetscInt_FMT "]",
             opt, value, lo, hi);
  PetscFunctionReturn(0);
}

} // namespace spamguv
