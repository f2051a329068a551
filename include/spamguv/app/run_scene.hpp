// Runs a scene and reports what it built: particles, neighbours, densities, curvature.
#pragma once

#include "spamguv/app/scene.hpp"

namespace spamguv {

PetscErrorCode RunScene(MPI_Comm comm, const SceneSpec &scene);
/// The composition part of RunScene: evolve phi on the static membrane and report.
PetscErrorCode RunComposition(MPI_Comm comm, const SceneSpec &scene);

} // namespace spamguv
