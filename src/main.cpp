// spamguv: lipid domains on giant unilamellar vesicles with smooth particle applied mechanics.
//
// Sample runs:
//   spamguv                                   default scene (annealed smooth vesicle)
//   spamguv -scene rough-vesicle -curv_estimator quadric
//   spamguv -study laplacian -study_n 4000,16000 -study_rho_star 2,8
//   mpiexec -n 2 spamguv -scene vesicle -log_view
#include "spamguv/errors.hpp"
#include "spamguv/operators.hpp"
#include "spamguv/report.hpp"
#include "spamguv/scene.hpp"
#include "spamguv/study.hpp"

#include <slepcsys.h>

#include <cstdio>
#include <cstdlib>

static const char help[] = "spamguv: SPAM composition dynamics on vesicles.\n"
                           "Choose a scene with -scene NAME or a study with -study NAME; -help lists all options.\n";

static PetscErrorCode Run() {
  using namespace spamguv;
  PetscFunctionBeginUser;
  PetscCall(RegisterLogEvents());
  char study[64] = "none";
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "spamguv", "spamguv");
  PetscCall(PetscOptionsString("-study", "Study to run instead of a scene: none, laplacian, bench, workprecision, temporal, stiffness, spatial or tstypes", nullptr, study, study, sizeof(study), nullptr));
  PetscOptionsEnd();
  if (std::string(study) == "laplacian") {
    PetscCall(RunLaplacianStudy(PETSC_COMM_WORLD));
  } else if (std::string(study) == "bench") {
    PetscCall(RunSpamBenchmark(PETSC_COMM_WORLD));
  } else if (std::string(study) == "workprecision" || std::string(study) == "temporal" || std::string(study) == "stiffness" ||
             std::string(study) == "spatial" || std::string(study) == "tstypes") {
    SceneSpec scene; // these studies run on a composition scene's options, smooth-static-ch by default
    PetscBool has_scene;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, "-scene", &has_scene));
    if (!has_scene) PetscCall(PetscOptionsSetValue(nullptr, "-scene", "smooth-static-ch"));
    PetscCall(LoadScene(PETSC_COMM_WORLD, &scene));
    PetscCheck(scene.composition, PETSC_COMM_WORLD, PETSC_ERR_USER_INPUT, "-study %s needs a composition scene (-scene smooth-static-ch, ...), not %s",
               study, scene.name.c_str());
    if (std::string(study) == "workprecision") PetscCall(RunWorkPrecisionStudy(PETSC_COMM_WORLD));
    else if (std::string(study) == "temporal") PetscCall(RunTemporalStudy(PETSC_COMM_WORLD));
    else if (std::string(study) == "stiffness") PetscCall(RunStiffnessStudy(PETSC_COMM_WORLD));
    else if (std::string(study) == "tstypes") PetscCall(RunTsTypesStudy(PETSC_COMM_WORLD));
    else PetscCall(RunSpatialStudy(PETSC_COMM_WORLD));
  } else {
    PetscCheck(std::string(study) == "none", PETSC_COMM_WORLD, PETSC_ERR_USER_INPUT,
               "Unknown study '%s' (option -study); known studies: none, laplacian, bench, workprecision, temporal, stiffness, spatial, tstypes", study);
    SceneSpec scene;
    PetscCall(LoadScene(PETSC_COMM_WORLD, &scene));
    PetscCall(RunScene(PETSC_COMM_WORLD, scene));
  }
  PetscFunctionReturn(0);
}

int main(int argc, char **argv) {
  using namespace spamguv;
  PetscCall(SlepcInitialize(&argc, &argv, nullptr, help));
  PetscCall(InstallErrorReporting(argc, argv));
  const PetscErrorCode ierr = Run();
  if (ierr && !(InputErrorReported() && InputErrorCollective())) {
    MPI_Abort(PETSC_COMM_WORLD, ierr); // an internal error (traceback printed) or one rank's input error
    return (int)ierr;
  }
  if (ierr && FileWriteFailed()) { // finalising would close the damaged file over its outputs
    std::fflush(stdout);
    std::fflush(stderr);
    std::_Exit(1);
  }
  if (!ierr) PetscCall(WarnUnusedOptions(PETSC_COMM_WORLD));
  PetscBool left = PETSC_FALSE;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-options_left", &left));
  if (!left) PetscCall(PetscOptionsSetValue(nullptr, "-options_left", "0")); // the warnings above say it better
  PetscCall(SlepcFinalize());
  return ierr ? 1 : 0;
}
