// spamguv: lipid domains on giant unilamellar vesicles with smooth particle applied mechanics.
//
// Sample runs:
//   spamguv                                   default scene (annealed smooth vesicle)
//   spamguv -scene rough-vesicle -curv_estimator quadric
//   spamguv -study laplacian -study_n 4000,16000 -study_rho_star 2,8
//   mpiexec -n 2 spamguv -scene vesicle -log_view
#include "spamguv/app/run_scene.hpp"
#include "spamguv/app/scene.hpp"
#include "spamguv/core/errors.hpp"
#include "spamguv/operators/operators.hpp"
#include "spamguv/studies/study.hpp"

#include <slepcsys.h>

#include <cstdio>
#include <cstdlib>

static const char help[] =
    "spamguv: SPAM composition dynamics on vesicles.\n"
    "Choose a scene with -scene NAME or a study with -study NAME; -help lists all options.\n";

using StudyFn = PetscErrorCode (*)(MPI_Comm);

// The studies, by -study name (PetscOptionsFList lists them under -help). Those of the second
// group run on a composition scene's options, smooth-static-ch unless -scene names another.
static PetscErrorCode StudyRegistry(PetscFunctionList *list, PetscFunctionList *on_scene) {
  using namespace spamguv;
  PetscFunctionBeginUser;
  PetscCall(PetscFunctionListAdd(list, "laplacian", RunLaplacianStudy));
  PetscCall(PetscFunctionListAdd(list, "bench", RunSpamBenchmark));
  const std::pair<const char *, StudyFn> scene_studies[] = {
      {"workprecision", RunWorkPrecisionStudy},
      {"temporal", RunTemporalStudy},
      {"stiffness", RunStiffnessStudy},
      {"spatial", RunSpatialStudy},
      {"tstypes", RunTsTypesStudy}};
  for (const auto &[name, fn] : scene_studies) {
    PetscCall(PetscFunctionListAdd(list, name, fn));
    PetscCall(PetscFunctionListAdd(on_scene, name, fn));
  }
  PetscFunctionReturn(0);
}

// Ends the process with status 1 at once: no atexit handlers (HDF5's closing of open files, the
// leak check), but what was printed reaches the terminal.
[[noreturn]] static void ExitNow() {
  std::fflush(stdout);
  std::fflush(stderr);
  std::_Exit(1);
}

static PetscErrorCode Run() {
  using namespace spamguv;
  PetscFunctionList studies = nullptr, on_scene = nullptr;
  char study[64] = "none";
  StudyFn run = nullptr, needs_scene = nullptr;
  PetscFunctionBeginUser;
  PetscCall(RegisterLogEvents());
  PetscCall(StudyRegistry(&studies, &on_scene));
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "spamguv", "spamguv");
  PetscCall(PetscOptionsFList("-study", "Study to run instead of a scene (none: the scene)",
                              nullptr, studies, study, study, sizeof(study), nullptr));
  PetscOptionsEnd();
  PetscCall(PetscFunctionListFind(studies, study, &run));
  PetscCall(PetscFunctionListFind(on_scene, study, &needs_scene));
  PetscCall(PetscFunctionListDestroy(&studies));
  PetscCall(PetscFunctionListDestroy(&on_scene));
  PetscCheck(run || std::string(study) == "none", PETSC_COMM_WORLD, PETSC_ERR_USER_INPUT,
             "Unknown study '%s' (option -study); known studies: none, laplacian, bench, "
             "workprecision, temporal, "
             "stiffness, spatial, tstypes",
             study);
  if (run && !needs_scene) {
    PetscCall(run(PETSC_COMM_WORLD));
    PetscFunctionReturn(0);
  }
  SceneSpec scene;
  if (needs_scene) {
    PetscBool has_scene;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, "-scene", &has_scene));
    if (!has_scene) PetscCall(PetscOptionsSetValue(nullptr, "-scene", "smooth-static-ch"));
  }
  PetscCall(LoadScene(PETSC_COMM_WORLD, &scene));
  if (!needs_scene) {
    PetscCall(RunScene(PETSC_COMM_WORLD, scene));
    PetscFunctionReturn(0);
  }
  PetscCheck(scene.composition, PETSC_COMM_WORLD, PETSC_ERR_USER_INPUT,
             "-study %s needs a composition scene (-scene smooth-static-ch, ...), not %s", study,
             scene.name.c_str());
  PetscCall(needs_scene(PETSC_COMM_WORLD));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv) {
  using namespace spamguv;
  PetscCall(SlepcInitialize(&argc, &argv, nullptr, help));
  PetscCall(InstallErrorReporting(argc, argv));
  const PetscErrorCode ierr = Run();
  if (ierr && !(InputErrorReported() && InputErrorCollective())) {
    MPI_Abort(PETSC_COMM_WORLD,
              ierr); // an internal error (traceback printed) or one rank's input error
    return (int)ierr;
  }
  if (ierr && FileWriteFailed())
    ExitNow(); // finalising would close the damaged file over its outputs
  if (!ierr) PetscCall(WarnUnusedOptions(PETSC_COMM_WORLD));
  PetscBool left = PETSC_FALSE;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-options_left", &left));
  if (!left)
    PetscCall(
        PetscOptionsSetValue(nullptr, "-options_left", "0")); // the warnings above say it better
  PetscCall(SlepcFinalize());
  // an input error unwound the run without freeing what it had made: the process ends here, as an
  // abort would, without a leak check of that unwinding
  if (ierr) ExitNow();
  return 0;
}
