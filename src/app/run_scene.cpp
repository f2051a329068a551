#include "spamguv/app/run_scene.hpp"

#include "spamguv/operators/operators.hpp"
#include "spamguv/studies/study.hpp"

namespace spamguv {

PetscErrorCode RunScene(MPI_Comm comm, const SceneSpec &scene) {
  GeometryParams g;
  SpamParams sp;
  CurvatureParams curv;
  ParticleSet ps;
  SpamSurface surf;
  AnnealReport ar;
  PetscMPIInt size;
  PetscFunctionBeginUser;
  if (scene.composition) PetscFunctionReturn(RunComposition(comm, scene));
  PetscCall(g.SetFromOptions(comm));
  PetscCall(sp.SetFromOptions(comm));
  if (scene.curvature) PetscCall(curv.SetFromOptions(comm));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const double t0 = MPI_Wtime();
  PetscCall(BuildVesicle(comm, g, sp.sigma, ps, &ar));
  const double t1 = MPI_Wtime();
  PetscCall(surf.Setup(ps, sp, g, scene.curvature ? &curv : nullptr));
  Mat lap;
  PetscCall(surf.AssembleLaplacian(sp.laplacian, &lap));
  const double t2 = MPI_Wtime();

  double nbr, rmin, rmax, rsum;
  PetscInt nmin, nmax;
  PetscCall(surf.NeighbourStats(&nbr, &nmin, &nmax));
  PetscCall(VecMin(surf.density(), nullptr, &rmin));
  PetscCall(VecMax(surf.density(), nullptr, &rmax));
  PetscCall(VecSum(surf.density(), &rsum));
  const double rho0 = ps.size() * ps.mass() / g.Area();
  PetscCall(PetscPrintf(comm, "spamguv %s (%s): scene %s on %d rank(s)\n", SPAMGUV_VERSION,
                        Revision(), scene.name.c_str(), size));
  PetscCall(PetscPrintf(comm, "  %s\n", scene.description.c_str()));
  PetscCall(PetscPrintf(
      comm, "  particles N = %" PetscInt_FMT ", sigma = %g um, rho* = %g, area %.2f um^2\n",
      ps.size(), sp.sigma, ps.size() * sp.sigma * sp.sigma / g.Area(), g.Area()));
  PetscCall(PetscPrintf(
      comm, "  anneal: %" PetscInt_FMT " steps, KE/N %.3e, max offset from surface %.3e um\n",
      ar.steps, ar.kinetic, ar.max_offset));
  PetscCall(PetscPrintf(
      comm, "  neighbours within sigma: mean %.2f, min %" PetscInt_FMT ", max %" PetscInt_FMT "\n",
      nbr, nmin, nmax));
  PetscCall(PetscPrintf(
      comm, "  density rho/rho0: mean %.4f, min %.4f, max %.4f (rho0 = N m / A = %.4f m_u/um^2)\n",
      rsum / ps.size() / rho0, rmin / rho0, rmax / rho0, rho0));
  if (scene.curvature) {
    const CurvatureReport &c = surf.curvature_report();
    PetscCall(PetscPrintf(comm,
                          "  curvature (%s estimator): <lap rho> = %.5g m_u/um^4, apparent radius "
                          "(Omega = 1) %.4g um",
                          curv.estimator == CurvatureEstimator::Density ? "density" : "quadric",
                          c.mean_lap_rho, c.apparent_radius));
    if (curv.estimator == CurvatureEstimator::Density)
      PetscCall(PetscPrintf(comm, ", Omega %.5g um^4/m_u", c.omega));
    PetscCall(PetscPrintf(comm, "\n"));
    PetscCall(PetscPrintf(comm,
                          "  H [1/um]: mean %.5f (sphere of equal area: %.5f), min %.5f, max %.5f, "
                          "rms deviation %.5f\n",
                          c.mean_h, -2.0 / g.EquivalentRadius(), c.min_h, c.max_h, c.rms_dev_h));
  }
  if (g.shape !=
      Shape::Ellipsoid) { // the test modes are eigenfunctions on the sphere and the patch only
    ModeError e;
    PetscCall(LaplacianModeError(surf, g, lap, 2, &e));
    PetscCall(PetscPrintf(
        comm, "  %s Laplacian on mode 2: Rayleigh-quotient error %.3f%%, pointwise %.3f%%\n",
        LaplacianNames()[(int)sp.laplacian].c_str(), 100 * e.rayleigh, 100 * e.pointwise));
  }
  PetscCall(PetscPrintf(comm, "  wall time: vesicle %.3f s, operators %.3f s\n", t1 - t0, t2 - t1));
  PetscCall(MatViewFromOptions(lap, nullptr, "-spam_lap_view"));
  PetscCall(VecViewFromOptions(surf.curvature() ? surf.curvature() : surf.density(), nullptr,
                               "-field_view"));
  PetscCall(MatDestroy(&lap));
  PetscFunctionReturn(0);
}

} // namespace spamguv
