// -study stiffness: extreme eigenvalues (SLEPc) of the assembled Laplacian and of the CH and LG
// Jacobians at a uniform state (the largest in magnitude and the rightmost, i.e. the slowest decay
// or the fastest linear growth, against the sphere's exact value), their stiffness ratio, the
// explicit stability limits they predict, and the limits observed by bisection from a small
// perturbation of that state.
#include "spamguv/core/checks.hpp"
#include "spamguv/operators/spectrum.hpp"
#include "spamguv/studies/scene_problem.hpp"
#include "spamguv/studies/study.hpp"

#include <cstdio>

namespace spamguv {

/// Stability boundaries of explicit schemes on the negative real axis, |lambda dt| < c.
static const double kEulerBoundary = 2.0, kRk4Boundary = 2.785293563405282;

double UniformStateRate(const FreeEnergyParams &fe, const CompositionParams &comp, double phi_u,
                        double lambda) {
  const double b = fe.d2V(phi_u) - fe.kappa * lambda; // B = V*'' - kappa L on the mode
  return comp.dynamics == Dynamics::CahnHilliard ? comp.mobility * lambda * b : -comp.gamma * b;
}

double SphereRightmost(const FreeEnergyParams &fe, const CompositionParams &comp, double r,
                       double phi_u) {
  double best = -INFINITY;
  for (int l = comp.dynamics == Dynamics::CahnHilliard ? 1 : 0; l <= 2000; ++l)
    best = std::max(best, UniformStateRate(fe, comp, phi_u, -l * (l + 1.0) / (r * r)));
  return best;
}

PetscErrorCode JacobianRightmost(double r, const FreeEnergyParams &fe,
                                 const CompositionParams &comp, double phi_u, Mat j, Vec ones,
                                 double *right, double *right_i, double *sphere) {
  const double v2 = fe.d2V(phi_u), q1 = 2.0 / (r * r);
  const bool ch = comp.dynamics == Dynamics::CahnHilliard;
  // a bound of the continuum spectrum (exact for a negative semidefinite L) plus a small margin of
  // the slowest mode's size
  const double growth = ch ? (v2 < 0 ? comp.mobility * v2 * v2 / (4 * fe.kappa) : 0.0)
                           : std::max(0.0, -comp.gamma * v2);
  const double margin = ch ? comp.mobility * q1 * (std::abs(v2) + fe.kappa * q1)
                           : comp.gamma * (std::abs(v2) + fe.kappa * q1);
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.study, 0, 0, 0, 0));
  // close to the bound: the spinodal's fastest modes are clustered, and shift-and-invert separates
  // them well only from nearby. An operator without the continuum's structure may have an
  // eigenvalue far right of the bound (a spurious growing mode) that shift-and-invert about it does
  // not see: a Krylov search for the largest real part finds it, and the target moves right of it
  double target = 1.02 * growth + 0.05 * margin, far, far_i;
  bool found;
  PetscCall(LargestRealEigenvalue(j, ch ? ones : nullptr, &far, &far_i, &found));
  if (found && far > target) target = far + 0.05 * std::max(margin, std::abs(far));
  PetscCall(RightmostEigenvalue(j, target, ch ? ones : nullptr, right, right_i));
  PetscCall(PetscLogEventEnd(kEvents.study, 0, 0, 0, 0));
  *sphere = SphereRightmost(fe, comp, r, phi_u);
  PetscFunctionReturn(0);
}

// The observed limit of an explicit scheme by bisection in [pred/2, 2 pred]; when that interval
// does not bracket it (the spectrum leaves the real axis, so the real-axis prediction is off) the
// study says so and records NaN instead of stopping.
static PetscErrorCode BracketedLimit(const SchemeContext &ctx, const char name[], Vec phi0,
                                     double pred, PetscInt steps, int iterations, double *dt,
                                     double *width) {
  PetscFunctionBeginUser;
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  const PetscErrorCode ierr =
      ObservedStabilityLimit(ctx, name, phi0, 0.5 * pred, 2.0 * pred, steps, iterations, dt, width);
  PetscPopErrorHandler();
  if (ierr == PETSC_ERR_NOT_CONVERGED) {
    PetscCall(PetscPrintf(PetscObjectComm((PetscObject)phi0),
                          "  %s: the observed limit is not within [%.4g, %.4g] us, half to twice "
                          "the prediction from the "
                          "largest eigenvalue on the real axis\n",
                          name, 0.5 * pred, 2.0 * pred));
    *dt = *width = NAN;
  } else
    PetscCall(ierr);
  PetscFunctionReturn(0);
}

PetscErrorCode RunStiffnessStudy(MPI_Comm comm) {
  PetscInt nlist[16] = {0}, nn = 16, steps = 400, iterations = 8;
  PetscBool set;
  double phi_u = 1.0, amplitude = 1e-4, bound = 0.0;
  int unstable = 0, spurious = 0;
  char out[PETSC_MAX_PATH_LEN] = "stiffness.csv";
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Stiffness study", "spamguv");
  PetscCall(PetscOptionsIntArray(
      "-stiff_n", "Particle counts (sigma from -geom_rho_star); default: the scene's N [-]",
      nullptr, nlist, &nn, &set));
  if (!set) nn = 1;
  PetscCall(PetscOptionsReal(
      "-stiff_phi", "Uniform state of the linearisation (default 1, the Landau minimum) [-]",
      nullptr, phi_u, &phi_u, nullptr));
  PetscCall(PetscOptionsReal("-stiff_amplitude",
                             "Amplitude of the random perturbation of the explicit runs [-]",
                             nullptr, amplitude, &amplitude, nullptr));
  PetscCall(PetscOptionsReal("-stiff_bound",
                             "max |phi| above which an explicit run counts as unstable [-]",
                             nullptr, bound, &bound, nullptr));
  PetscCall(PetscOptionsInt("-stiff_steps", "Steps of each explicit run of the bisection [-]",
                            nullptr, steps, &steps, nullptr));
  PetscCall(PetscOptionsInt("-stiff_bisections", "Bisection steps of the observed limit [-]",
                            nullptr, iterations, &iterations, nullptr));
  PetscCall(PetscOptionsString("-stiff_file", "CSV file of the study", nullptr, out, out,
                               sizeof(out), nullptr));
  PetscOptionsEnd();
  PetscCall(CheckPositive(comm, "-stiff_amplitude", amplitude, ""));
  if (bound == 0.0) bound = std::abs(phi_u) + 100 * amplitude;
  PetscCall(CheckRange(comm, "-stiff_bound", bound, std::abs(phi_u) + amplitude, INFINITY, false,
                       false, ""));
  PetscCall(CheckIntRange(comm, "-stiff_steps", steps, 10, 100000000));
  PetscCall(CheckIntRange(comm, "-stiff_bisections", iterations, 0, 60));
  for (PetscInt q = 0; q < nn; ++q)
    if (set) PetscCall(CheckIntRange(comm, "-stiff_n", nlist[q], 10, 100000000));

  FILE *csv = nullptr;
  PetscCall(PetscFOpen(comm, out, "w", &csv));
  PetscCall(PetscFPrintf(comm, csv,
                         "n,sigma,operator,lap_max,lap_max_imag,lap_l1,lap_ratio,dynamics,jac_max,"
                         "jac_max_imag,jac_right,jac_right_imag,"
                         "jac_right_sphere,jac_ratio,"
                         "euler_predicted,euler_observed,rk4_predicted,rk4_observed,bracket\n"));
  for (PetscInt q = 0; q < nn; ++q) {
    SceneProblem sc;
    PetscCall(sc.Read(comm));
    if (set) {
      sc.g.n_particles = nlist[q];
      sc.sp.sigma = std::sqrt(sc.g.rho_star * sc.g.Area() / nlist[q]);
    }
    sc.ip.type = InitialType::Noise;
    sc.ip.mean = phi_u;
    sc.ip.amplitude = amplitude;
    PetscCall(sc.Build(comm));
    const double r = sc.g.radius;
    double lmax, lmax_i, l1;
    Vec v;
    PetscCall(VecDuplicate(sc.phi0, &v));
    PetscCall(PetscLogEventBegin(kEvents.study, 0, 0, 0, 0));
    PetscCall(LargestMagnitudeEigenvalue(sc.lap, false, &lmax, &lmax_i));
    PetscCall(NearestEigenpair(sc.lap, -2.0 / (r * r), false, &l1, v));
    PetscCall(PetscLogEventEnd(kEvents.study, 0, 0, 0, 0));
    PetscCall(PetscPrintf(
        comm,
        "\nN = %" PetscInt_FMT
        ", sigma = %.4g um, Laplacian %s: lambda_max = %.5g%+.2gi 1/um^2, l = 1 eigenvalue %.5g "
        "(exact %.5g), stiffness ratio |lambda_max / lambda_1| = %.4g\n",
        sc.ps.size(), sc.sp.sigma, LaplacianNames()[(int)sc.sp.laplacian].c_str(), lmax, lmax_i, l1,
        -2.0 / (r * r), std::abs(lmax / l1)));
    PetscCall(PetscPrintf(comm,
                          "  %-3s %12s %10s | %12s %12s %10s | %11s %11s %7s | %11s %11s %7s\n", "",
                          "J lambda_max", "imag", "J rightmost", "sphere", "stiffness",
                          "Euler pred", "observed", "ratio", "RK4 pred", "observed", "ratio"));
    Vec uniform, ones;
    PetscCall(VecDuplicate(sc.phi0, &uniform));
    PetscCall(VecSet(uniform, phi_u));
    PetscCall(VecDuplicate(sc.phi0, &ones));
    PetscCall(VecSet(ones, 1.0));
    for (Dynamics dyn : {Dynamics::CahnHilliard, Dynamics::LandauGinzburg}) {
      SchemeContext ctx = sc.Context(1.0);
      ctx.comp.dynamics = dyn;
      ctx.comp.stat = CompositionStat::None; // the linearisation about a uniform state, no feedback
      ctx.blowup = bound;
      CompositionProblem problem;
      PetscCall(problem.Setup(sc.surf, sc.lap, sc.surf.curvature(), ctx.fe, ctx.comp, ctx.area));
      Mat j;
      double jmax, jmax_i;
      PetscCall(problem.model().Linearisation(uniform, &j));
      PetscCall(PetscLogEventBegin(kEvents.study, 0, 0, 0, 0));
      PetscCall(LargestMagnitudeEigenvalue(j, false, &jmax, &jmax_i));
      PetscCall(PetscLogEventEnd(kEvents.study, 0, 0, 0, 0));
      double right, right_i, right_exact;
      PetscCall(
          JacobianRightmost(r, ctx.fe, ctx.comp, phi_u, j, ones, &right, &right_i, &right_exact));
      const double pe = kEulerBoundary / std::abs(jmax), pr = kRk4Boundary / std::abs(jmax);
      // about a linearly unstable state (the spinodal) every scheme grows, so there is no limit to
      // observe
      double oe = NAN, orr = NAN, we = NAN, wr = NAN;
      // growth where the sphere's every mode decays comes from the operator, not the physics: an
      // eigenvalue of L with a positive real part, or with |Im| > |Re|, makes the CH rate
      // M lambda (V'' - kappa lambda) positive (docs/theory.md 4.1, docs/studies.md)
      const bool grows = right > 0, physical = right_exact > 0;
      if (grows && !physical) {
        ++spurious;
        PetscCall(PetscPrintf(
            comm,
            "  %s: a spurious growing mode (rate %.4g 1/us, imag %.3g) where every mode of the "
            "sphere decays (fastest "
            "%.4g 1/us): the %s Laplacian is not W-symmetric; -spam_laplacian cotangent is\n",
            dyn == Dynamics::CahnHilliard ? "CH" : "LG", right, right_i, right_exact,
            LaplacianNames()[(int)sc.sp.laplacian].c_str()));
      }
      if (!grows) {
        PetscCall(BracketedLimit(ctx, "euler", sc.phi0, pe, steps, (int)iterations, &oe, &we));
        PetscCall(BracketedLimit(ctx, "rk/4", sc.phi0, pr, steps, (int)iterations, &orr, &wr));
      } else if (physical) {
        ++unstable;
      }
      const char *dn = dyn == Dynamics::CahnHilliard ? "CH" : "LG";
      PetscCall(PetscPrintf(comm,
                            "  %-3s %12.5g %10.2g | %12.5g %12.5g %10.4g | %11.4e %11.4e %7.3f | "
                            "%11.4e %11.4e %7.3f\n",
                            dn, jmax, jmax_i, right, right_exact, std::abs(jmax / right), pe, oe,
                            oe / pe, pr, orr, orr / pr));
      PetscCall(PetscFPrintf(comm, csv,
                             "%d,%.6g,%s,%.8g,%.3g,%.8g,%.6g,%s,%.8g,%.3g,%.8g,%.3g,%.8g,%.6g,%.6e,"
                             "%.6e,%.6e,%.6e,%.3g\n",
                             (int)sc.ps.size(), sc.sp.sigma,
                             LaplacianNames()[(int)sc.sp.laplacian].c_str(), lmax, lmax_i, l1,
                             std::abs(lmax / l1), dn, jmax, jmax_i, right, right_i, right_exact,
                             std::abs(jmax / right), pe, oe, pr, orr, std::max(we, wr)));
    }
    PetscCall(VecDestroy(&uniform));
    PetscCall(VecDestroy(&ones));
    PetscCall(VecDestroy(&v));
  }
  PetscCall(PetscFClose(comm, csv));
  if (unstable)
    PetscCall(PetscPrintf(comm,
                          "\nphi = %g is linearly unstable (the rightmost eigenvalue is its "
                          "fastest growth rate): no explicit limit is observed.\n",
                          phi_u));
  if (spurious)
    PetscCall(PetscPrintf(comm,
                          "\nphi = %g is linearly stable on the sphere, but %d Jacobian(s) above "
                          "have a spurious growing mode of the operator: no "
                          "explicit limit is observed for them.\n",
                          phi_u, spurious));
  PetscCall(PetscPrintf(
      comm,
      "\nJacobians at the uniform phi = %g; predicted limits |lambda_max dt| < 2 (Euler) and 2.785 "
      "(RK4); observed: bisection "
      "over %" PetscInt_FMT
      " steps from noise of amplitude %g, unstable when max |phi| > %g. Table written to %s\n",
      phi_u, steps, amplitude, bound, out));
  PetscFunctionReturn(0);
}

} // namespace spamguv
