#include "spamguv/core/common.hpp"

namespace spamguv {

LogEvents kEvents{};

PetscErrorCode WeightedSum(Vec x, Vec w, PetscScalar *s) {
  PetscFunctionBeginUser;
  if (w)
    PetscCall(VecDot(x, w, s));
  else
    PetscCall(VecSum(x, s));
  PetscFunctionReturn(0);
}

PetscErrorCode VecRange(Vec x, PetscReal *lo, PetscReal *hi) {
  const PetscScalar *a;
  PetscInt nl;
  PetscReal local[2] = {PETSC_MAX_REAL, PETSC_MAX_REAL}, global[2]; // min x, min -x
  PetscFunctionBeginUser;
  PetscCall(VecGetLocalSize(x, &nl));
  PetscCall(VecGetArrayRead(x, &a));
  for (PetscInt i = 0; i < nl; ++i) {
    const PetscReal v = PetscRealPart(a[i]);
    if (v < local[0]) local[0] = v;
    if (-v < local[1]) local[1] = -v;
  }
  PetscCall(VecRestoreArrayRead(x, &a));
  PetscCallMPI(
      MPIU_Allreduce(local, global, 2, MPIU_REAL, MPIU_MIN, PetscObjectComm((PetscObject)x)));
  *lo = global[0];
  *hi = -global[1];
  PetscFunctionReturn(0);
}

PetscErrorCode RegisterLogEvents() {
  static bool done = false;
  PetscClassId id;
  PetscFunctionBeginUser;
  if (done) PetscFunctionReturn(0);
  PetscCall(PetscClassIdRegister("spamguv", &id));
  PetscCall(PetscLogEventRegister("SpamGeometry", id, &kEvents.geometry));
  PetscCall(PetscLogEventRegister("SpamAnneal", id, &kEvents.anneal));
  PetscCall(PetscLogEventRegister("SpamGhosts", id, &kEvents.ghosts));
  PetscCall(PetscLogEventRegister("SpamNeighbours", id, &kEvents.neighbours));
  PetscCall(PetscLogEventRegister("SpamAssemble", id, &kEvents.assemble));
  PetscCall(PetscLogEventRegister("SpamCurvature", id, &kEvents.curvature));
  PetscCall(PetscLogEventRegister("SpamStudy", id, &kEvents.study));
  PetscCall(PetscLogEventRegister("SpamOutput", id, &kEvents.output));
  PetscCall(PetscLogEventRegister("SpamCheckpoint", id, &kEvents.checkpoint));
  PetscCall(PetscLogEventRegister("MemSubsteps", id, &kEvents.membrane_step));
  PetscCall(PetscLogEventRegister("MemForces", id, &kEvents.membrane_forces));
  PetscCall(PetscLogEventRegister("SpamRefill", id, &kEvents.refill));
  PetscCall(PetscLogEventRegister("SpamTriangulate", id, &kEvents.triangulate));
  PetscCall(PetscLogEventRegister("CoupledStep", id, &kEvents.coupled));
  PetscCall(PetscLogEventRegister("ChFactorMake", id, &kEvents.ch_factor_make));
  PetscCall(PetscLogEventRegister("ChFactorApply", id, &kEvents.ch_factor_apply));
  done = true;
  PetscFunctionReturn(0);
}

std::uint64_t Hash64(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  // splitmix64 finaliser applied to a combination of the three words
  std::uint64_t z =
      seed * 0x9E3779B97F4A7C15ULL ^ (stream + 0x632BE59BD9B4E019ULL) * 0xBF58476D1CE4E5B9ULL;
  z ^= index + 0x94D049BB133111EBULL + (z << 6) + (z >> 2);
  for (int r = 0; r < 2; ++r) {
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z = z ^ (z >> 31);
  }
  return z;
}

double Uniform01(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  return (Hash64(seed, stream, index) >> 11) * 0x1.0p-53;
}

PetscErrorCode OptionsEnumByName(PetscOptionItems *PetscOptionsObject, const char opt[],
                                 const char text[], const std::vector<std::string> &names,
                                 int *value, PetscBool *set) {
  char buf[256];
  std::string known;
  PetscFunctionBeginUser;
  for (const auto &n : names)
    known += (known.empty() ? "" : ", ") + n;
  PetscCall(PetscStrncpy(buf, names[*value].c_str(), sizeof(buf)));
  PetscCall(PetscOptionsString(opt, text, nullptr, buf, buf, sizeof(buf), set));
  for (size_t k = 0; k < names.size(); ++k)
    if (names[k] == buf) {
      *value = (int)k;
      PetscFunctionReturn(0);
    }
  SETERRQ(PETSC_COMM_SELF, PETSC_ERR_USER_INPUT,
          "Unknown value '%s' for option %s; known values: %s", buf, opt, known.c_str());
}

PetscErrorCode OptionsBoolChecked(PetscOptionItems *PetscOptionsObject, const char opt[],
                                  const char text[], PetscBool current, PetscBool *value,
                                  PetscBool *set) {
  char buf[256] = "";
  PetscBool found = PETSC_FALSE, known = PETSC_TRUE;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetString(PetscOptionsObject->options, PetscOptionsObject->prefix, opt, buf,
                                  sizeof(buf), &found));
  if (found && buf[0]) {
    known = PETSC_FALSE;
    for (const char *v : {"true", "false", "1", "0", "yes", "no", "on", "off"}) {
      PetscBool eq;
      PetscCall(PetscStrcasecmp(buf, v, &eq));
      known = (PetscBool)(known || eq);
    }
  }
  PetscCheck(known, PETSC_COMM_SELF, PETSC_ERR_USER_INPUT,
             "Unknown value '%s' for option %s; allowed: true or false (also 1, 0, yes, no, on, "
             "off; none means true)",
             buf, opt);
  PetscCall(PetscOptionsBool(opt, text, nullptr, current, value, set));
  PetscFunctionReturn(0);
}

} // namespace spamguv
