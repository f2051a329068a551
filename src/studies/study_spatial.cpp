// -study spatial: N-refinement on the sphere. (1) The linearised CH rate of a Y_l^0 mode about a
// uniform state, s_h = (f, J f)_V / (f, f)_V with J the assembled Jacobian, against the exact
// s = M* lambda (-kappa lambda + V*''(phi0)), lambda = -l(l+1)/R^2, for each Laplacian; (2) the
// scene's dynamics at each N: free energy and an interface length from phi at the end time.
#include "spamguv/core/checks.hpp"
#include "spamguv/studies/scene_problem.hpp"
#include "spamguv/studies/study.hpp"

#include <cstdio>

namespace spamguv {

PetscErrorCode ModeRate(const SpamSurface &s, const GeometryParams &g, Mat jac, int l,
                        double *rate) {
  Vec f, jf;
  const PetscScalar *a, *b;
  PetscFunctionBeginUser;
  PetscCall(s.particles().CreateField("f", &f));
  PetscCall(VecDuplicate(f, &jf));
  PetscScalar *w;
  PetscCall(VecGetArray(f, &w));
  for (PetscInt i = 0; i < s.particles().owned(); ++i)
    w[i] = ModeValue(g, l, s.particles().pos()[i]);
  PetscCall(VecRestoreArray(f, &w));
  PetscCall(MatMult(jac, f, jf));
  double loc[2] = {0, 0}, glob[2];
  PetscCall(VecGetArrayRead(f, &a));
  PetscCall(VecGetArrayRead(jf, &b));
  for (PetscInt i = 0; i < s.particles().owned(); ++i) {
    loc[0] += s.areas()[i] * a[i] * b[i];
    loc[1] += s.areas()[i] * a[i] * a[i];
  }
  PetscCall(VecRestoreArrayRead(jf, &b));
  PetscCall(VecRestoreArrayRead(f, &a));
  PetscCallMPI(MPIU_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_SUM, s.particles().comm()));
  *rate = glob[0] / glob[1];
  PetscCall(VecDestroy(&f));
  PetscCall(VecDestroy(&jf));
  PetscFunctionReturn(0);
}

PetscErrorCode InterfaceLength(const SpamSurface &s, Vec phi, double *length) {
  Mat grad;
  Vec gphi;
  const PetscScalar *gp;
  PetscInt nl;
  PetscFunctionBeginUser;
  PetscCall(s.AssembleGradient(&grad));
  PetscCall(MatCreateVecs(grad, nullptr, &gphi));
  PetscCall(MatMult(grad, phi, gphi));
  PetscCall(VecGetLocalSize(phi, &nl));
  PetscCall(VecGetArrayRead(gphi, &gp));
  double loc = 0.0;
  for (PetscInt i = 0; i < nl; ++i)
    loc += s.areas()[i] * std::sqrt(gp[3 * i] * gp[3 * i] + gp[3 * i + 1] * gp[3 * i + 1] +
                                    gp[3 * i + 2] * gp[3 * i + 2]);
  PetscCall(VecRestoreArrayRead(gphi, &gp));
  PetscCallMPI(MPIU_Allreduce(&loc, length, 1, MPI_DOUBLE, MPI_SUM, s.particles().comm()));
  *length *= 0.5; // phi changes by 2 across an interface between the wells at -1 and 1
  PetscCall(VecDestroy(&gphi));
  PetscCall(MatDestroy(&grad));
  PetscFunctionReturn(0);
}

PetscErrorCode RunSpatialStudy(MPI_Comm comm) {
  PetscInt nlist[16] = {1000, 4000, 16000}, nn = 16, l = 3;
  PetscBool set;
  std::vector<std::string> ops = {"seed", "brookshaw", "corrected"};
  double phi_u = 1.0, scene_time = 0.0;
  char scheme_text[256] = "bdf:1e-3", out[PETSC_MAX_PATH_LEN] = "spatial.csv";
  PetscFunctionBeginUser;
  PetscCall(
      ReadStringList(comm, "-spatial_laplacians", "Laplacians of the mode-rate series", &ops));
  PetscOptionsBegin(comm, nullptr, "Spatial convergence study", "spamguv");
  PetscCall(PetscOptionsIntArray("-spatial_n",
                                 "Particle counts, coarse to fine (sigma from -geom_rho_star) [-]",
                                 nullptr, nlist, &nn, &set));
  if (!set) nn = 3;
  PetscCall(
      PetscOptionsInt("-spatial_l", "Degree l of the Y_l^0 mode [-]", nullptr, l, &l, nullptr));
  PetscCall(PetscOptionsReal("-spatial_phi", "Uniform state of the linearisation [-]", nullptr,
                             phi_u, &phi_u, nullptr));
  PetscCall(PetscOptionsReal("-spatial_scene_time",
                             "End time of the scene runs at each N (0: none) [us]", nullptr,
                             scene_time, &scene_time, nullptr));
  PetscCall(PetscOptionsString("-spatial_scheme", "Scheme of the scene runs", nullptr, scheme_text,
                               scheme_text, sizeof(scheme_text), nullptr));
  PetscCall(PetscOptionsString("-spatial_file", "CSV file of the study", nullptr, out, out,
                               sizeof(out), nullptr));
  PetscOptionsEnd();
  PetscCall(CheckIntRange(comm, "-spatial_l", l, 1, 30));
  PetscCall(CheckRange(comm, "-spatial_scene_time", scene_time, 0.0, INFINITY, true, false, "us"));
  for (PetscInt q = 0; q < nn; ++q)
    PetscCall(CheckIntRange(comm, "-spatial_n", nlist[q], 100, 100000000));
  std::vector<LaplacianType> types;
  for (const auto &o : ops) {
    int t = -1;
    for (size_t k = 0; k < LaplacianNames().size(); ++k)
      if (LaplacianNames()[k] == o) t = (int)k;
    PetscCheck(t >= 0, comm, PETSC_ERR_USER_INPUT,
               "Unknown value '%s' for option -spatial_laplacians; known values: seed, brookshaw, "
               "corrected",
               o.c_str());
    types.push_back((LaplacianType)t);
  }
  SchemeSpec scheme;
  PetscCall(ParseScheme(comm, "-spatial_scheme", scheme_text, &scheme));
  FILE *csv = nullptr;
  PetscCall(PetscFOpen(comm, out, "w", &csv));
  PetscCall(PetscFPrintf(comm, csv, "part,n,sigma,operator,value,exact,error,order\n"));

  PetscCall(PetscPrintf(
      comm, "Spatial convergence on the sphere: linearised CH rate of Y_%d^0 about phi = %g\n",
      (int)l, phi_u));
  PetscCall(PetscPrintf(comm, "%-10s %8s %8s %13s %13s %10s %6s\n", "operator", "N", "sigma",
                        "s_h [1/us]", "s exact", "rel error", "order"));
  for (LaplacianType t : types) {
    double prev = NAN;
    for (PetscInt q = 0; q < nn; ++q) {
      SceneProblem sc;
      PetscCall(sc.Read(comm));
      PetscCheck(sc.g.shape == Shape::Sphere, comm, PETSC_ERR_USER_INPUT,
                 "-study spatial needs -geom_shape sphere");
      sc.g.n_particles = nlist[q];
      sc.sp.sigma = std::sqrt(sc.g.rho_star * sc.g.Area() / nlist[q]);
      sc.sp.laplacian = t;
      // the corrected operator's support grows under refinement (x 1.25 per N x 4), as in
      // tests/convergence
      sc.sp.corrected_neighbours =
          30.0 * std::pow(nlist[q] / 4000.0, std::log(1.25) / std::log(4.0));
      sc.fe.coupling = Coupling::None;
      sc.comp.dynamics = Dynamics::CahnHilliard;
      PetscCall(sc.Build(comm));
      CompositionProblem problem;
      PetscCall(problem.Setup(sc.surf, sc.lap, nullptr, sc.fe, sc.comp, sc.g.Area()));
      Vec u;
      Mat j;
      PetscCall(VecDuplicate(sc.phi0, &u));
      PetscCall(VecSet(u, phi_u));
      PetscCall(problem.model().Linearisation(u, &j));
      double sh;
      PetscCall(ModeRate(sc.surf, sc.g, j, (int)l, &sh));
      const double lam = MakeMode(sc.g, (int)l).lambda;
      const double s = UniformStateRate(sc.fe, sc.comp, phi_u, lam),
                   err = std::abs(sh - s) / std::abs(s);
      const double order =
          q > 0 ? std::log(prev / err) / std::log(std::sqrt((double)nlist[q] / nlist[q - 1])) : NAN;
      PetscCall(PetscPrintf(comm, "%-10s %8" PetscInt_FMT " %8.4f %13.6e %13.6e %10.3e %6.2f\n",
                            LaplacianNames()[(int)t].c_str(), sc.ps.size(), sc.sp.sigma, sh, s, err,
                            order));
      PetscCall(PetscFPrintf(comm, csv, "rate,%d,%.6g,%s,%.10e,%.10e,%.6e,%.4f\n",
                             (int)sc.ps.size(), sc.sp.sigma, LaplacianNames()[(int)t].c_str(), sh,
                             s, err, order));
      prev = err;
      PetscCall(VecDestroy(&u));
    }
  }
  PetscCall(
      PetscPrintf(comm, "order: log(e_coarse / e_fine) / log(h_coarse / h_fine), h ~ N^(-1/2)\n"));

  if (scene_time > 0) {
    PetscCall(PetscPrintf(
        comm,
        "\nScene runs to t = %g us with %s (the scene's Laplacian, sigma from -geom_rho_star)\n",
        scene_time, scheme_text));
    PetscCall(PetscPrintf(comm, "%8s %8s %12s %12s %12s %12s %8s %8s\n", "N", "sigma",
                          "free energy", "mixing", "interface", "A / interface", "steps",
                          "cpu [s]"));
    for (PetscInt q = 0; q < nn; ++q) {
      SceneProblem sc;
      PetscCall(sc.Read(comm));
      sc.g.n_particles = nlist[q];
      sc.sp.sigma = std::sqrt(sc.g.rho_star * sc.g.Area() / nlist[q]);
      PetscCall(sc.Build(comm));
      SchemeContext ctx = sc.Context(scene_time);
      Vec phi;
      SchemeResult r;
      PetscCall(VecDuplicate(sc.phi0, &phi));
      PetscCall(RunScheme(ctx, scheme, sc.phi0, phi, &r));
      double len = NAN;
      if (r.ok) PetscCall(InterfaceLength(sc.surf, phi, &len));
      PetscCall(PetscPrintf(comm,
                            "%8" PetscInt_FMT " %8.4f %12.6g %12.6g %12.5g %12.5g %8d %8.2f %s\n",
                            sc.ps.size(), sc.sp.sigma, r.energy.total(), r.energy.mixing, len,
                            sc.g.Area() / len, (int)r.steps, r.cpu, r.ok ? "" : r.reason.c_str()));
      PetscCall(PetscFPrintf(comm, csv, "scene_energy,%d,%.6g,%s,%.10e,,,\n", (int)sc.ps.size(),
                             sc.sp.sigma, LaplacianNames()[(int)sc.sp.laplacian].c_str(),
                             r.energy.total()));
      PetscCall(PetscFPrintf(comm, csv, "scene_interface,%d,%.6g,%s,%.10e,,,\n", (int)sc.ps.size(),
                             sc.sp.sigma, LaplacianNames()[(int)sc.sp.laplacian].c_str(), len));
      PetscCall(VecDestroy(&phi));
    }
    PetscCall(PetscPrintf(
        comm, "interface: (1/2) sum_i V_i |grad phi|_i with the seed's gradient (Eq 34) [um]\n"));
  }
  PetscCall(PetscFClose(comm, csv));
  PetscCall(PetscPrintf(comm, "Table written to %s\n", out));
  PetscFunctionReturn(0);
}

} // namespace spamguv
