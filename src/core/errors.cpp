#include "spamguv/core/errors.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <string>
#include <vector>

namespace spamguv {

namespace {

bool input_error = false;              // the error being unwound was printed as one line
bool input_collective = true;          // ... and was raised on every rank (else the run must abort)
std::vector<std::string> user_options; // the command line's option names, in order
std::vector<std::pair<std::string, std::string>> user_values; // and each with the word after it

// Codes that spamguv raises for what the user asked (a value out of range, an unreadable file,
// a run that stopped with a remedy). Raised by PETSc itself, only an unknown type counts: its
// other errors point to a bug of the program and keep the traceback.
bool IsInputError(PetscErrorCode n, const char *file) {
  const bool ours =
      file && std::strncmp(file, SPAMGUV_SOURCE_DIR, std::strlen(SPAMGUV_SOURCE_DIR)) == 0;
  if (file && (std::strstr(file, "/options.c") || std::strstr(file, "/aoptions.c")))
    return true; // PETSc could not parse an option's value
  switch (n) {
  case PETSC_ERR_USER_INPUT:
  case PETSC_ERR_ARG_UNKNOWN_TYPE:
    return true;
  case PETSC_ERR_ARG_OUTOFRANGE:
  case PETSC_ERR_ARG_WRONG:
  case PETSC_ERR_ARG_INCOMP:
  case PETSC_ERR_FILE_OPEN:
  case PETSC_ERR_FILE_READ:
  case PETSC_ERR_FILE_WRITE:
  case PETSC_ERR_FILE_UNEXPECTED:
  case PETSC_ERR_NOT_CONVERGED:
  case PETSC_ERR_SUP:
    return ours;
  default:
    return false;
  }
}

PetscErrorCode ReportError(MPI_Comm comm, int line, const char *fun, const char *file,
                           PetscErrorCode n, PetscErrorType p, const char *mess, void *ctx) {
  if (p == PETSC_ERROR_INITIAL) input_error = IsInputError(n, file);
  if (!input_error) return PetscTraceBackErrorHandler(comm, line, fun, file, n, p, mess, ctx);
  if (p == PETSC_ERROR_INITIAL) {
    PetscMPIInt rank = 0, size = 1, world = 1;
    if (comm != MPI_COMM_NULL) {
      MPI_Comm_rank(comm, &rank);
      MPI_Comm_size(comm, &size);
    }
    MPI_Comm_size(PETSC_COMM_WORLD, &world);
    input_collective = size == world;
    if (!rank) {
      // PETSc's parse errors quote the value but not the option: name it from the command line
      std::string where;
      const char *quoted = mess ? std::strstr(mess, "Input string ") : nullptr;
      if (quoted) {
        std::string value = quoted + std::strlen("Input string ");
        value = value.substr(0, value.find(' '));
        for (const auto &[name, word] : user_values)
          if (word == value) where = "Option " + name + ": ";
      }
      std::fprintf(stderr, "spamguv: error: %s%s\n", where.c_str(), mess ? mess : "(no message)");
      std::fflush(stderr);
    }
  }
  return n;
}

struct Reason {
  const char *prefix, *text;
};

// The part of spamguv that reads each option family; the first matching prefix wins.
const Reason kReasons[] = {
    {"-fe_a", "only the Landau potential reads it (-fe_potential landau)"},
    {"-fe_n", "only the Landau potential reads it (-fe_potential landau)"},
    {"-fe_m", "only the Landau potential reads it (-fe_potential landau)"},
    {"-fe_lambda", "only a curvature coupling reads it (-fe_coupling quadratic or linear)"},
    {"-comp_mobility", "only Cahn-Hilliard dynamics reads it (-comp_dynamics ch)"},
    {"-comp_stat_gain",
     "only the feedback composition-stat reads it (-comp_dynamics lg -comp_stat feedback)"},
    {"-geom_patch_", "only the flat patch reads it (-geom_shape patch)"},
    {"-geom_axes", "only the ellipsoid reads it (-geom_shape ellipsoid)"},
    {"-geom_band_rows", "only -geom_order bands reads it"},
    {"-geom_bump_", "only vesicles with -geom_bumps > 0 read it"},
    {"-geom_anneal_", "only an annealed vesicle made anew reads it (not -geom_surface raw, nor one "
                      "from -geom_cache)"},
    {"-probe_", "only the dent scenes read it (smooth-dent-ch, smooth-dent-lg, ...: the probe)"},
    {"-mem_", "only scenes whose membrane moves read it (the dent scenes)"},
    {"-couple_", "only scenes whose membrane moves read it (the dent scenes)"},
    {"-stiff_", "only -study stiffness reads it"},
    {"-wp_", "only -study workprecision reads it"},
    {"-tc_", "only -study temporal reads it"},
    {"-tt_", "only -study tstypes reads it"},
    {"-spatial_", "only -study spatial reads it"},
    {"-study_", "only -study laplacian reads it"},
    {"-bench_", "only -study bench reads it"},
    {"-spam_corrected_", "only -spam_laplacian corrected reads it"},
    {"-comp_imex_",
     "only the IMEX formulation reads it (-comp_formulation imex, or -ts_type arkimex)"},
    {"-comp_stat", "only Landau-Ginzburg dynamics reads it (-comp_dynamics lg)"},
    {"-comp_gamma", "only Landau-Ginzburg dynamics reads it (-comp_dynamics lg)"},
    {"-comp_ch_pc", "only Cahn-Hilliard dynamics reads it (-comp_dynamics ch)"},
    {"-ch_", "only the factored Cahn-Hilliard preconditioner reads it (-comp_dynamics ch, "
             "-comp_ch_pc factored)"},
    {"-fe_c_", "only the quartic potential reads it (-fe_potential quartic)"},
    {"-fe_rho_s", "only the quartic potential reads it (-fe_potential quartic)"},
    {"-out_interval", "only an output series reads it (-out_file)"},
    {"-out_overwrite", "only an output series reads it (-out_file)"},
    {"-comp_", "only scenes and studies with composition dynamics read it"},
    {"-fe_", "only scenes and studies with composition dynamics read it"},
    {"-init_", "only scenes and studies with composition dynamics read it"},
    {"-mon_", "only scenes with composition dynamics read it"},
    {"-out_", "only scenes with composition dynamics read it"},
    {"-checkpoint", "only scenes with composition dynamics read it"},
    {"-compare_final_state", "only scenes with composition dynamics read it"},
    {"-restart", "only scenes with composition dynamics read it"},
    {"-ts_",
     "the time stepper of this run does not read it (which -ts_ options apply depends on -ts_type, "
     "and a scene without composition dynamics has no time stepper)"},
    {"-snes_",
     "the solvers of this run do not read it (-comp_formulation and -ts_type decide which exist)"},
    {"-ksp_",
     "the solvers of this run do not read it (-comp_formulation and -ts_type decide which exist)"},
    {"-pc_",
     "the solvers of this run do not read it (-comp_formulation and -ts_type decide which exist)"},
};

const char *const kUnknown =
    "no part of spamguv reads it: is it misspelt? (-help lists every option)";

} // namespace

const char *UnusedOptionReason(const char *name) {
  for (const Reason &r : kReasons)
    if (std::strncmp(name, r.prefix, std::strlen(r.prefix)) == 0) return r.text;
  return kUnknown;
}

static bool write_failed = false;

void MarkFileWriteFailed() {
  write_failed = true;
}

bool FileWriteFailed() {
  return write_failed;
}

bool InputErrorReported() {
  return input_error;
}

bool InputErrorCollective() {
  return input_collective;
}

PetscErrorCode InstallErrorReporting(int argc, char **argv) {
  PetscBool debug = PETSC_FALSE, info = PETSC_FALSE;
  PetscFunctionBeginUser;
  for (int k = 1; k < argc; ++k)
    if (argv[k][0] == '-' && argv[k][1] != '\0' && !std::isdigit((unsigned char)argv[k][1]) &&
        argv[k][1] != '.') {
      if (std::find(user_options.begin(), user_options.end(), argv[k]) == user_options.end())
        user_options.emplace_back(argv[k]);
      user_values.emplace_back(argv[k], k + 1 < argc ? argv[k + 1] : "");
    }
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-debug_errors", &debug, nullptr));
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-info", &info));
  if (debug || info) PetscFunctionReturn(0);
  PetscCall(PetscPushErrorHandler(ReportError, nullptr));
  // every HDF5 failure reaches the user as spamguv's own message (naming the option and the file)
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  PetscFunctionReturn(0);
}

PetscErrorCode WarnUnusedOptions(MPI_Comm comm) {
  PetscInt n;
  char **names, **values;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsLeftGet(nullptr, &n, &names, &values));
  // PETSc's own options of the finalisation (-options_left, -log_view, -malloc_dump, ...) are
  // read after this point
  const char *late[] = {"-options_", "-log_", "-malloc",  "-memory_", "-objects_",
                        "-viewer_",  "-help", "-version", "-info",    "-debug_errors"};
  for (const std::string &given : user_options)
    for (PetscInt k = 0; k < n; ++k)
      if (std::none_of(std::begin(late), std::end(late),
                       [&](const char *p) { return given.rfind(p, 0) == 0; }))
        if (given == std::string("-") + names[k]) {
          PetscCall(PetscPrintf(comm, "  warning: option %s was given but not used: %s\n",
                                given.c_str(), UnusedOptionReason(given.c_str())));
          break;
        }
  // a scene's own settings that this run does not apply (its -fe_lambda under -fe_coupling none)
  // are no mistake: drop them, so that -options_left lists only the user's and unknown ones
  std::vector<std::string> drop;
  for (PetscInt k = 0; k < n; ++k) {
    const std::string name = std::string("-") + names[k];
    if (std::find(user_options.begin(), user_options.end(), name) == user_options.end() &&
        std::strcmp(UnusedOptionReason(name.c_str()), kUnknown) != 0)
      drop.push_back(name);
  }
  PetscCall(PetscOptionsLeftRestore(nullptr, &n, &names, &values));
  for (const std::string &name : drop)
    PetscCall(PetscOptionsClearValue(nullptr, name.c_str()));
  PetscFunctionReturn(0);
}

} // namespace spamguv
