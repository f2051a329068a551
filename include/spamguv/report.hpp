// Runs a scene and reports what it built: particles, neighbours, densities, curvature.
#pragma once

#include "spamguv/scene.hpp"

namespace spamguv {

PetscErrorCode RunScene(MPI_Comm comm, const SceneSpec &scene);

} // namespace spamguv
