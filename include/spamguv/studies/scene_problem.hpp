// A composition problem as the studies build it from a scene's options: the vesicle, its SPAM
// surface and Laplacian, and the initial composition, ready for RunScheme.
#pragma once

#include "spamguv/studies/scheme.hpp"

namespace spamguv {

/// Reads and checks the options of a composition problem (-geom_*, -spam_*, -fe_*, -comp_*,
/// -init_*, and -curv_* when there is a coupling), so that bad input fails before anything is
/// built.
PetscErrorCode ReadProblemOptions(MPI_Comm comm, GeometryParams &g, SpamParams &sp,
                                  CurvatureParams &curv, FreeEnergyParams &fe,
                                  CompositionParams &comp, InitialParams &ip);

/// A composition problem built from the scene's options (-geom_*, -spam_*, -fe_*, -comp_*,
/// -init_*): Read() the options, adjust the parameters if needed, then Build().
struct SceneProblem {
  GeometryParams g;
  SpamParams sp;
  CurvatureParams curv;
  FreeEnergyParams fe;
  CompositionParams comp;
  InitialParams ip;
  ParticleSet ps;
  SpamSurface surf;
  Mat lap = nullptr;
  Vec phi0 = nullptr;
  SceneProblem() = default;
  SceneProblem(const SceneProblem &) = delete;
  ~SceneProblem();
  PetscErrorCode Read(MPI_Comm comm);
  PetscErrorCode Build(MPI_Comm comm);
  SchemeContext Context(double t_end) const;
  /// Runs the reference ref (of option opt) from phi0 into a new *phi_ref; fails if it fails.
  /// *change = ||phi_ref - phi0|| / ||phi0||.
  PetscErrorCode Reference(MPI_Comm comm, const char opt[], const SchemeSpec &ref,
                           const SchemeContext &ctx, Vec *phi_ref, SchemeResult *rr,
                           double *change) const;
};

} // namespace spamguv
