#include "spamguv/studies/scene_problem.hpp"

namespace spamguv {

SceneProblem::~SceneProblem() {
  MatDestroy(&lap);
  VecDestroy(&phi0);
}

PetscErrorCode ReadProblemOptions(MPI_Comm comm, GeometryParams &g, SpamParams &sp,
                                  CurvatureParams &curv, FreeEnergyParams &fe,
                                  CompositionParams &comp, InitialParams &ip) {
  PetscFunctionBeginUser;
  PetscCall(g.SetFromOptions(comm));
  PetscCall(sp.SetFromOptions(comm));
  PetscCall(fe.SetFromOptions(comm));
  PetscCall(comp.SetFromOptions(comm));
  PetscCall(ip.SetFromOptions(comm));
  PetscCall(fe.Check(comm));
  PetscCall(comp.Check(comm));
  PetscCall(ip.Check(comm));
  if (fe.coupling != Coupling::None) PetscCall(curv.SetFromOptions(comm));
  PetscFunctionReturn(0);
}

PetscErrorCode SceneProblem::Read(MPI_Comm comm) {
  return ReadProblemOptions(comm, g, sp, curv, fe, comp, ip);
}

PetscErrorCode SceneProblem::Build(MPI_Comm comm) {
  PetscFunctionBeginUser;
  PetscCall(MatDestroy(&lap));
  PetscCall(VecDestroy(&phi0));
  PetscCall(BuildVesicle(comm, g, sp.sigma, ps, nullptr));
  PetscCall(surf.Setup(ps, sp, g, fe.coupling != Coupling::None ? &curv : nullptr));
  PetscCall(surf.AssembleLaplacian(sp.laplacian, &lap));
  PetscCall(ps.CreateField("phi", &phi0));
  PetscCall(SetInitialComposition(ps, ip, phi0));
  PetscFunctionReturn(0);
}

PetscErrorCode SceneProblem::Reference(MPI_Comm comm, const char opt[], const SchemeSpec &ref,
                                       const SchemeContext &ctx, Vec *phi_ref, SchemeResult *rr,
                                       double *change) const {
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(phi0, phi_ref));
  PetscCall(RunScheme(ctx, ref, phi0, *phi_ref, rr));
  PetscCheck(rr->ok, comm, PETSC_ERR_NOT_CONVERGED, "The reference %s (option %s) failed: %s",
             ref.text.c_str(), opt, rr->reason.c_str());
  PetscCall(RelativeDistance(phi0, *phi_ref, change));
  PetscFunctionReturn(0);
}

SchemeContext SceneProblem::Context(double t_end) const {
  SchemeContext c;
  c.surface = &surf;
  c.lap = lap;
  c.h = surf.curvature();
  c.fe = fe;
  c.comp = comp;
  c.area = g.Area();
  c.t_end = t_end;
  return c;
}

} // namespace spamguv
