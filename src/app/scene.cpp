#include "spamguv/app/scene.hpp"

#include "spamguv/core/option_defaults.hpp"

#include <fstream>

namespace spamguv {

const std::vector<SceneSpec> &SceneRegistry() {
  static const std::vector<SceneSpec> scenes = {
      {"vesicle",
       "Annealed smooth vesicle (R = 12.6 um, rho* = 2): density, operators and curvature "
       "diagnostics",
       true},
      {"rough-vesicle", "Annealed rough vesicle: loose constraint, early stop", true},
      {"patch", "Flat periodic patch: operators against Fourier modes", false},
      {"smooth-static-ch",
       "Smooth static vesicle, Cahn-Hilliard, a* = 0.2, Lambda* = 8, 700 us (Figs 1b, 2a)", true,
       true},
      {"smooth-static-ch-noise",
       "Smooth static vesicle, Cahn-Hilliard with thermal noise at the seed's k_B T, on the "
       "cotangent Laplacian, 700 us",
       true, true},
      {"smooth-static-lg",
       "Smooth static vesicle, Landau-Ginzburg with composition-stat, a* = 0.2, Lambda* = 8, 700 "
       "us (Figs 1b, 2a)",
       true, true},
      {"rough-static-ch",
       "Rough static vesicle, Cahn-Hilliard, a* = 0.4, Lambda* = 5, 700 us (Fig 1a)", true, true},
      {"rough-static-lg",
       "Rough static vesicle, Landau-Ginzburg with composition-stat, a* = 0.4, Lambda* = 5, 700 us "
       "(Fig 1a)",
       true, true},
      {"smooth-dent-ch",
       "Smooth vesicle dented by two probes along x, Cahn-Hilliard, a* = 0.2, Lambda* = 8, 700 us "
       "(Figs 2b, 3)",
       true, true, true},
      {"smooth-dent-lg",
       "Smooth vesicle dented by two probes along x, Landau-Ginzburg, a* = 0.2, Lambda* = 8, 700 "
       "us (Fig 2b)",
       true, true, true},
      {"smooth-dent-ch-l4",
       "Smooth vesicle dented by two probes along x, Cahn-Hilliard, a* = 0.2, Lambda* = 4, 700 us "
       "(Fig 2c)",
       true, true, true},
      {"smooth-dent-lg-l4",
       "Smooth vesicle dented by two probes along x, Landau-Ginzburg, a* = 0.2, Lambda* = 4, 700 "
       "us (Fig 2c)",
       true, true, true},
      {"pfhub1a",
       "PFHub benchmark 1a: Cahn-Hilliard spinodal decomposition on the flat periodic square 200 x "
       "200",
       false, true},
      {"pfhub1a-noise",
       "PFHub benchmark 1a with thermal noise (kT = 1e-3): the trapezoidal rule at fixed "
       "steps",
       false, true},
      {"nucleation",
       "A metastable mixture (c0 = 0.38) on the flat periodic square 100 x 100: a domain "
       "nucleates only with thermal noise",
       false, true},
      {"pfhub1d",
       "PFHub benchmark 1d: Cahn-Hilliard spinodal decomposition on the sphere of radius 100",
       false, true},
      {"flat-spinodal",
       "Spinodal decomposition on a flat periodic patch, Cahn-Hilliard with the quartic well, no "
       "curvature",
       false, true},
  };
  return scenes;
}

PetscErrorCode ParseOptionsFile(MPI_Comm comm, const std::string &path,
                                std::vector<std::pair<std::string, std::string>> &entries,
                                int depth) {
  PetscFunctionBeginUser;
  PetscCheck(depth < 16, comm, PETSC_ERR_USER_INPUT, "%s: include depth above 16 (include cycle?)",
             path.c_str());
  std::ifstream in(path, std::ios::binary);
  PetscCheck(in.good(), comm, PETSC_ERR_FILE_OPEN, "Cannot open options file %s", path.c_str());
  const std::string dir =
      path.find('/') == std::string::npos ? "." : path.substr(0, path.rfind('/'));
  std::string line;
  int lineno = 0, found = 0;
  while (std::getline(in, line)) {
    ++lineno;
    for (unsigned char c : line)
      PetscCheck(c == '\t' || c == '\r' || (c >= 32 && c < 127), comm, PETSC_ERR_USER_INPUT,
                 "%s:%d: not a text options file (byte 0x%02x)", path.c_str(), lineno, (unsigned)c);
    std::string key, value;
    SplitOptionLine(line, &key, &value);
    if (key.empty()) continue;
    if (key == "include") {
      PetscCheck(!value.empty() && value.find_first_of(" \t") == std::string::npos, comm,
                 PETSC_ERR_USER_INPUT, "%s:%d: expected 'include FILE'", path.c_str(), lineno);
      PetscCall(ParseOptionsFile(comm, dir + "/" + value, entries, depth + 1));
      ++found;
      continue;
    }
    PetscCheck(IsOptionName(key), comm, PETSC_ERR_USER_INPUT,
               "%s:%d: expected '-option [value]' or 'include FILE', got '%s'", path.c_str(),
               lineno, key.c_str());
    entries.emplace_back(key, value);
    ++found;
  }
  PetscCheck(found > 0, comm, PETSC_ERR_USER_INPUT,
             "%s: no options in the file (empty options file)", path.c_str());
  PetscFunctionReturn(0);
}

PetscErrorCode LoadScene(MPI_Comm comm, SceneSpec *spec) {
  char name[256] = "vesicle", dir[PETSC_MAX_PATH_LEN] = SPAMGUV_SOURCE_DIR "/options";
  std::string known;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Scene", "spamguv");
  PetscCall(PetscOptionsString("-scene", "Scene to run (see options/)", nullptr, name, name,
                               sizeof(name), nullptr));
  PetscCall(PetscOptionsString("-scene_dir", "Directory of the scene options files", nullptr, dir,
                               dir, sizeof(dir), nullptr));
  PetscOptionsEnd();
  const SceneSpec *found = nullptr;
  for (const auto &s : SceneRegistry()) {
    known += (known.empty() ? "" : ", ") + s.name;
    if (s.name == name) found = &s;
  }
  PetscCheck(found, comm, PETSC_ERR_USER_INPUT,
             "Unknown scene '%s' (option -scene); known scenes: %s", name, known.c_str());
  std::vector<std::pair<std::string, std::string>> entries;
  PetscCall(ParseOptionsFile(comm, std::string(dir) + "/" + name + ".opts", entries));
  // later lines win among the file's own entries; the command line wins over all of them
  for (size_t k = 0; k < entries.size(); ++k) {
    bool later = false;
    for (size_t q = k + 1; q < entries.size(); ++q)
      later |= entries[q].first == entries[k].first;
    PetscBool on_cmdline;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, entries[k].first.c_str(), &on_cmdline));
    if (later || on_cmdline) continue;
    PetscCall(
        PetscOptionsSetValue(nullptr, entries[k].first.c_str(),
                             entries[k].second.empty() ? nullptr : entries[k].second.c_str()));
  }
  *spec = *found;
  PetscFunctionReturn(0);
}

} // namespace spamguv
