#include "spamguv/studies/study.hpp"

#include "spamguv/core/checks.hpp"

#include <cmath>
#include <cstdio>

namespace spamguv {

double Legendre(int l, double x) {
  double p0 = 1.0, p1 = x;
  if (l == 0) return p0;
  for (int n = 2; n <= l; ++n) {
    const double p2 = ((2.0 * n - 1.0) * x * p1 - (n - 1.0) * p0) / n;
    p0 = p1;
    p1 = p2;
  }
  return p1;
}

static const Vec3 kModeAxis = Vec3(0.3, -0.5, 0.81).normalized();

TestMode MakeMode(const GeometryParams &g, int k) {
  if (g.shape == Shape::Patch) {
    const double q = 2.0 * M_PI * k / g.patch_side;
    return {k, -q * q};
  }
  return {k, -k * (k + 1.0) / (g.radius * g.radius)};
}

double ModeValue(const GeometryParams &g, int k, const Vec3 &x) {
  if (g.shape == Shape::Patch) return std::cos(2.0 * M_PI * k * x.x() / g.patch_side);
  return Legendre(k, x.normalized().dot(kModeAxis));
}

PetscErrorCode LaplacianModeError(const SpamSurface &s, const GeometryParams &g, Mat lap, int k,
                                  ModeError *err) {
  const ParticleSet &ps = s.particles();
  const TestMode mode = MakeMode(g, k);
  Vec f, lf;
  PetscScalar *a;
  const PetscScalar *b;
  PetscFunctionBeginUser;
  PetscCall(ps.CreateField("f", &f));
  PetscCall(VecDuplicate(f, &lf));
  PetscCall(VecGetArray(f, &a));
  for (PetscInt i = 0; i < ps.owned(); ++i)
    a[i] = ModeValue(g, k, ps.pos()[i]);
  PetscCall(VecRestoreArray(f, &a));
  PetscCall(MatMult(lap, f, lf));
  double loc[4] = {0, 0, 0, 0}, glob[4];
  PetscCall(VecGetArrayRead(f, &b));
  const PetscScalar *c;
  PetscCall(VecGetArrayRead(lf, &c));
  const PetscScalar *lumped =
      nullptr; // the operator's own weights where it has them (W L symmetric)
  if (s.lumped_areas()) PetscCall(VecGetArrayRead(s.lumped_areas(), &lumped));
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    const double v = lumped ? PetscRealPart(lumped[i]) : s.areas()[i],
                 e = c[i] - mode.lambda * b[i];
    loc[0] += v * e * e;
    loc[1] += v * mode.lambda * mode.lambda * b[i] * b[i];
    loc[2] += v * b[i] * c[i];
    loc[3] += v * b[i] * b[i];
  }
  if (lumped) PetscCall(VecRestoreArrayRead(s.lumped_areas(), &lumped));
  PetscCall(VecRestoreArrayRead(lf, &c));
  PetscCall(VecRestoreArrayRead(f, &b));
  PetscCallMPI(MPIU_Allreduce(loc, glob, 4, MPI_DOUBLE, MPI_SUM, ps.comm()));
  err->pointwise = std::sqrt(glob[0] / glob[1]);
  err->rq = glob[2] / glob[3];
  err->rayleigh = std::abs(err->rq - mode.lambda) / std::abs(mode.lambda);
  PetscCall(VecDestroy(&f));
  PetscCall(VecDestroy(&lf));
  PetscFunctionReturn(0);
}

PetscErrorCode RunLaplacianStudy(MPI_Comm comm) {
  PetscInt nn = 16, nr = 16, kmax = 10;
  PetscInt nlist[16] = {4000, 16000};
  PetscReal rlist[16] = {2.0, 8.0};
  char out[PETSC_MAX_PATH_LEN] = "laplacian_study.csv";
  PetscBool set;
  GeometryParams g;
  SpamParams sp;
  PetscFunctionBeginUser;
  PetscCall(g.SetFromOptions(comm));
  PetscCall(sp.SetFromOptions(comm));
  PetscOptionsBegin(comm, nullptr, "Laplacian study", "spamguv");
  PetscCall(PetscOptionsIntArray("-study_n", "Particle counts N of the study [-]", nullptr, nlist,
                                 &nn, &set));
  if (!set) nn = 2;
  PetscCall(PetscOptionsRealArray("-study_rho_star", "Reduced densities rho* of the study [-]",
                                  nullptr, rlist, &nr, &set));
  if (!set) nr = 2;
  PetscCall(PetscOptionsInt("-study_kmax", "Highest mode l (sphere) or k (patch) [-]", nullptr,
                            kmax, &kmax, nullptr));
  PetscCall(PetscOptionsString("-study_output", "CSV file of the study's table", nullptr, out, out,
                               sizeof(out), nullptr));
  PetscOptionsEnd();
  PetscCall(CheckIntRange(comm, "-study_kmax", kmax, 1, 64));
  PetscCheck(g.shape != Shape::Ellipsoid, comm, PETSC_ERR_USER_INPUT,
             "-study laplacian needs -geom_shape sphere or patch (exact eigenfunctions known), not "
             "ellipsoid");
  for (PetscInt q = 0; q < nn; ++q)
    PetscCall(CheckIntRange(comm, "-study_n", nlist[q], 10, 100000000));
  for (PetscInt q = 0; q < nr; ++q)
    PetscCall(CheckPositive(comm, "-study_rho_star", rlist[q], "(dimensionless)"));

  FILE *csv = nullptr;
  PetscCall(PetscFOpen(comm, out, "w", &csv));
  PetscCall(PetscFPrintf(comm, csv,
                         "shape,rho_star,n,sigma,neighbours,operator,mode,lambda,rayleigh_quotient,"
                         "rayleigh_error,pointwise_error\n"));
  PetscCall(PetscPrintf(comm, "Laplacian verification on %s (mode axis tilted; errors in %%)\n",
                        g.shape == Shape::Patch ? "the flat patch, cos(2 pi k x/L)"
                                                : "the sphere, Y_l^0"));
  for (PetscInt r = 0; r < nr; ++r)
    for (PetscInt q = 0; q < nn; ++q) {
      GeometryParams gq = g;
      gq.rho_star = rlist[r];
      gq.n_particles = nlist[q];
      SpamParams sq = sp;
      sq.sigma = std::sqrt(rlist[r] * g.Area() / nlist[q]);
      sq.laplacian = LaplacianType::Corrected; // set up with the corrected support too
      ParticleSet ps;
      SpamSurface surf;
      PetscCall(BuildVesicle(comm, gq, sq.sigma, ps, nullptr));
      PetscCall(surf.Setup(ps, sq, gq, nullptr));
      double nbr;
      PetscInt nmin, nmax;
      PetscCall(surf.NeighbourStats(&nbr, &nmin, &nmax));
      PetscCall(PetscPrintf(comm,
                            "\nrho* = %g, N = %" PetscInt_FMT
                            ", sigma = %.4g um, neighbours within sigma %.1f (min %" PetscInt_FMT
                            ")\n",
                            rlist[r], ps.size(), sq.sigma, nbr, nmin));
      PetscCall(PetscPrintf(comm, "  %-10s %-9s", "operator", "error"));
      for (PetscInt k = 1; k <= kmax; ++k)
        PetscCall(PetscPrintf(comm, " %7s%-2" PetscInt_FMT, "l=", k));
      PetscCall(PetscPrintf(comm, "\n"));
      for (int t = 0; t < (int)LaplacianNames().size(); ++t) {
        Mat lap;
        bool ok = true;
        if ((LaplacianType)t == LaplacianType::Corrected) PetscCall(surf.CorrectedAvailable(&ok));
        if (!ok) { // too few neighbours within the support at this density: report, go on
          PetscCall(PetscPrintf(comm, "  %-10s (too few neighbours within the support)\n",
                                LaplacianNames()[t].c_str()));
          continue;
        }
        PetscCall(PetscLogEventBegin(kEvents.study, 0, 0, 0, 0));
        PetscCall(surf.AssembleLaplacian((LaplacianType)t, &lap));
        PetscCall(PetscLogEventEnd(kEvents.study, 0, 0, 0, 0));
        std::vector<ModeError> errs(kmax);
        for (PetscInt k = 1; k <= kmax; ++k) {
          PetscCall(LaplacianModeError(surf, gq, lap, (int)k, &errs[k - 1]));
          PetscCall(PetscFPrintf(
              comm, csv,
              "%s,%g,%" PetscInt_FMT ",%.6g,%.3f,%s,%" PetscInt_FMT ",%.8g,%.8g,%.6e,%.6e\n",
              g.shape == Shape::Patch ? "patch" : "sphere", rlist[r], ps.size(), sq.sigma, nbr,
              LaplacianNames()[t].c_str(), k, MakeMode(gq, (int)k).lambda, errs[k - 1].rq,
              errs[k - 1].rayleigh, errs[k - 1].pointwise));
        }
        PetscCall(PetscPrintf(comm, "  %-10s %-9s", LaplacianNames()[t].c_str(), "rayleigh"));
        for (const auto &e : errs)
          PetscCall(PetscPrintf(comm, " %9.3f", 100 * e.rayleigh));
        PetscCall(PetscPrintf(comm, "\n  %-10s %-9s", "", "pointwise"));
        for (const auto &e : errs)
          PetscCall(PetscPrintf(comm, " %9.3f", 100 * e.pointwise));
        PetscCall(PetscPrintf(comm, "\n"));
        PetscCall(MatDestroy(&lap));
      }
    }
  PetscCall(PetscFClose(comm, csv));
  PetscCall(PetscPrintf(comm, "\nTable written to %s\n", out));
  PetscFunctionReturn(0);
}

} // namespace spamguv
