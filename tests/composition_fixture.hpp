// A composition problem on a vesicle built in code, shared by the composition and dynamics tests.
#pragma once

#include "spamguv/physics/initial.hpp"
#include "spamguv/timestepping/composition.hpp"
#include "test_util.hpp"

namespace spamguv::test {

struct CompositionRun {
  GeometryParams g;
  SpamParams sp;
  CurvatureParams curv;
  FreeEnergyParams fe;
  CompositionParams comp;
  ParticleSet ps;
  SpamSurface s;
  CompositionProblem problem;
  Mat lap = nullptr;
  Vec phi = nullptr;
  ~CompositionRun() {
    MatDestroy(&lap);
    VecDestroy(&phi);
  }
  /// Vesicle, operators (curvature only with a coupling), problem and an empty phi.
  PetscErrorCode Build(MPI_Comm comm = PETSC_COMM_SELF) {
    PetscFunctionBeginUser;
    PetscCall(BuildVesicle(comm, g, sp.sigma, ps, nullptr));
    PetscCall(s.Setup(ps, sp, g, fe.coupling != Coupling::None ? &curv : nullptr));
    PetscCall(s.AssembleLaplacian(sp.laplacian, &lap));
    PetscCall(problem.Setup(s, lap, s.curvature(), fe, comp, g.Area()));
    PetscCall(ps.CreateField("phi", &phi));
    PetscFunctionReturn(0);
  }
};

/// The small rough vesicle most dynamics tests run on: N = 600, 20 bumps, rho* = 2.
inline void SmallRoughVesicle(CompositionRun &r) {
  r.g = Sphere(600, 2.0, Surface::Rough, 100);
  r.g.bumps = 20;
  r.sp.sigma = SigmaFor(r.g);
}

} // namespace spamguv::test
