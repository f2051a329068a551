#include "spamguv/physics/free_energy.hpp"

#include "spamguv/core/checks.hpp"

#include <cmath>

namespace spamguv {

static const std::vector<std::string> kPotentialNames = {"landau", "quartic"};
static const std::vector<std::string> kCouplingNames = {"none", "quadratic", "linear"};

PetscErrorCode FreeEnergyParams::SetFromOptions(MPI_Comm comm) {
  int p = (int)potential, c = (int)coupling;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Free energy (scaled, Eqs 4-15)", "spamguv");
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-fe_potential",
                              "Local potential: landau (Eq 7) or quartic (PFHub 1)",
                              kPotentialNames, &p, nullptr));
  // each potential's and the coupling's own options are read only where they apply (all under
  // -help)
  const bool help = PetscOptionsObject->printhelp, landau = (Potential)p == Potential::Landau;
  if (help || landau) {
    PetscCall(PetscOptionsReal(
        "-fe_a", "Relative demixing strength a* = b* (Table 1: 0.4 rough, 0.2 smooth) [1/um^2]",
        nullptr, a_star, &a_star, nullptr));
    PetscCall(PetscOptionsInt("-fe_n", "Landau exponent n (Eq 7) [-]", nullptr, n, &n, nullptr));
    PetscCall(
        PetscOptionsInt("-fe_m", "Landau exponent m < n (Eq 7) [-]", nullptr, m, &m, nullptr));
  }
  if (help || !landau) {
    PetscCall(PetscOptionsReal("-fe_rho_s", "Quartic well height rho_s [1/um^2]", nullptr, rho_s,
                               &rho_s, nullptr));
    PetscCall(PetscOptionsReal("-fe_c_alpha", "Quartic well minimum c_alpha [-]", nullptr, c_alpha,
                               &c_alpha, nullptr));
    PetscCall(PetscOptionsReal("-fe_c_beta", "Quartic well minimum c_beta > c_alpha [-]", nullptr,
                               c_beta, &c_beta, nullptr));
  }
  PetscCall(PetscOptionsReal("-fe_kappa",
                             "Gradient coefficient kappa (1 in the seed's scaled form) [-]",
                             nullptr, kappa, &kappa, nullptr));
  PetscCall(OptionsEnumByName(
      PetscOptionsObject, "-fe_coupling",
      "Curvature coupling: quadratic (Lambda* phi H^2, Eq 11), linear (Lambda* phi H) or none",
      kCouplingNames, &c, nullptr));
  if (help || (Coupling)c != Coupling::None)
    PetscCall(PetscOptionsReal(
        "-fe_lambda",
        "Curvature coupling Lambda* (Table 1: 5 rough, 8 smooth) [- quadratic, 1/um linear]",
        nullptr, lambda_star, &lambda_star, nullptr));
  PetscOptionsEnd();
  potential = (Potential)p;
  coupling = (Coupling)c;
  PetscFunctionReturn(0);
}

PetscErrorCode FreeEnergyParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  if (potential == Potential::Landau) {
    PetscCall(CheckRange(comm, "-fe_a", a_star, 0.0, INFINITY, true, false, "1/um^2"));
    PetscCall(CheckIntRange(comm, "-fe_m", m, 1, 100));
    PetscCheck(n > m, comm, PETSC_ERR_USER_INPUT,
               "Options -fe_n = %" PetscInt_FMT " and -fe_m = %" PetscInt_FMT " need n > m (Eq 7)",
               n, m);
    PetscCall(CheckIntRange(comm, "-fe_n", n, 2, 100));
  } else {
    PetscCall(CheckRange(comm, "-fe_rho_s", rho_s, 0.0, INFINITY, true, false, "1/um^2"));
    PetscCheck(c_beta > c_alpha, comm, PETSC_ERR_USER_INPUT,
               "Options -fe_c_alpha = %g and -fe_c_beta = %g need c_alpha < c_beta", c_alpha,
               c_beta);
  }
  PetscCall(CheckRange(comm, "-fe_kappa", kappa, 0.0, INFINITY, false, false, "(dimensionless)"));
  PetscCall(
      CheckRange(comm, "-fe_lambda", lambda_star, -INFINITY, INFINITY, false, false, "(finite)"));
  PetscFunctionReturn(0);
}

double FreeEnergyParams::V(double p) const {
  if (potential == Potential::Quartic)
    return rho_s * std::pow(p - c_alpha, 2) * std::pow(c_beta - p, 2);
  return a_star * (std::pow(p, (double)n) / n - std::pow(p, (double)m) / m);
}

double FreeEnergyParams::dV(double p) const {
  if (potential == Potential::Quartic)
    return 2.0 * rho_s * (p - c_alpha) * (c_beta - p) * (c_beta + c_alpha - 2.0 * p);
  return a_star * (std::pow(p, (double)(n - 1)) - std::pow(p, (double)(m - 1)));
}

double FreeEnergyParams::d2V(double p) const {
  if (potential == Potential::Quartic) {
    const double u = p - c_alpha, v = c_beta - p;
    return 2.0 * rho_s * (u * u + v * v - 4.0 * u * v);
  }
  const double dm = m >= 2 ? (m - 1) * std::pow(p, (double)(m - 2)) : 0.0;
  return a_star * ((n - 1) * std::pow(p, (double)(n - 2)) - dm);
}

double FreeEnergyParams::C(double p, double h) const {
  return p * dC(h);
}

double FreeEnergyParams::dC(double h) const {
  switch (coupling) {
  case Coupling::Quadratic:
    return lambda_star * h * h;
  case Coupling::Linear:
    return lambda_star * h;
  case Coupling::None:
    return 0.0;
  }
  return 0.0;
}

} // namespace spamguv
