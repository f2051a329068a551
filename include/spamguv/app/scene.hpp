// The scene registry: the one place that decides what a run builds. A scene is a name, an options
// file in options/ (composed from parts with `include`), and the list of components it needs.
#pragma once

#include <petsc.h>

#include <string>
#include <vector>

namespace spamguv {

struct SceneSpec {
  std::string name;
  std::string description;
  bool curvature = true; ///< build the curvature field H (composition scenes: only with a coupling)
  bool composition = false; ///< evolve the composition (CH or LG)
  bool membrane = false; ///< move the membrane (elastic SPAM, probes) while the composition evolves
};

/// Known scenes.
const std::vector<SceneSpec> &SceneRegistry();

/// Reads -scene (default "vesicle"), finds its options file under -scene_dir and inserts the
/// options it sets that the command line does not. Unknown names fail listing the known ones.
PetscErrorCode LoadScene(MPI_Comm comm, SceneSpec *spec);

/// Parses an options file of `-option [value]` lines, `# comments` and `include FILE` lines
/// (relative to the including file); later lines override earlier ones. Malformed lines fail
/// with file and line number.
PetscErrorCode ParseOptionsFile(MPI_Comm comm, const std::string &path,
                                std::vector<std::pair<std::string, std::string>> &entries,
                                int depth = 0);

} // namespace spamguv
