// Elastic membrane SPAM (seed, "Elastic membrane SPAM", Eqs 23-28): particles move in 3-D under
//   a_i = -sum_j m [(P/rho^2)_i + (P/rho^2)_j] grad_i W_ij + f_i / m - gamma v_i        (Eq 26)
// with the plane stress P_i = -lambda_i ((A/A0)_i - 1) (Eq 24), (A/A0)_i = rho_i0 / rho_i (Eq 28)
// and lambda_i = lambda0 + (lambda0 / eps) phi_i (Eq 25), advanced by velocity Verlet substeps.
// The forces are the exact negative gradient of the elastic energy
//   E = sum_i m lambda_i / (2 rho_i0) (rho_i0 / rho_i - 1)^2.
#pragma once

#include "spamguv/particles/neighbours.hpp"

namespace spamguv {

class Probe;

struct MembraneParams {
  double lambda0 =
      5.4;           ///< modulus lambda0 (Table 1 value in program units, see theory.md) [m_u/us^2]
  double eps = 10.0; ///< eps of lambda = lambda0 + (lambda0/eps) phi (Eq 25) [-]
  double damping = 0.0;  ///< velocity damping rate gamma [1/us]
  double cfl = 0.25;     ///< substep as a fraction of sigma / c_max [-]
  PetscInt substeps = 0; ///< forced substeps per coupling interval (0: from the CFL) [-]
  double rest_tol =
      1e-8; ///< kinetic energy per particle below which the membrane is at rest [m_u um^2/us^2]
  double wake_tol =
      1e-4; ///< change of the stress since rest, relative to lambda0, that sets it moving again [-]
  double skin = 0.3; ///< Verlet skin of the membrane's neighbour list [sigma]

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
  double Lambda(double phi) const { return lambda0 + lambda0 / eps * phi; }
};

/// Largest stable velocity-Verlet substep in units of sigma / c_max (measured; docs/theory.md).
constexpr double kMembraneStableCfl = 0.5;

struct MembraneCounters {
  PetscInt substeps = 0;         ///< velocity Verlet substeps taken [-]
  PetscInt intervals_moved = 0;  ///< coupling intervals with substeps [-]
  PetscInt intervals_rested = 0; ///< coupling intervals skipped at rest [-]
  PetscInt forces = 0;           ///< force evaluations [-]
  PetscInt builds = 0;           ///< neighbour list builds of the membrane [-]
};

class Membrane {
public:
  Membrane() = default;
  Membrane(const Membrane &) = delete;
  Membrane &operator=(const Membrane &) = delete;
  ~Membrane();

  /// Takes the current positions as the reference state (rho_i0 = rho_i, at rest) with lambda0
  /// everywhere. probe may be nullptr. Collective.
  PetscErrorCode Setup(ParticleSet &ps, const MembraneParams &mp, double sigma, Probe *probe);
  /// lambda_i from phi (Eq 25); phi == nullptr sets lambda0. Collective.
  PetscErrorCode SetComposition(Vec phi);
  /// Advances from t0 to t1 (substeps from the CFL or the forced count), unless the membrane is at
  /// rest and nothing moves it; *moved tells whether any particle moved. Collective.
  PetscErrorCode Advance(double t0, double t1, bool *moved);
  /// One velocity Verlet substep from time t. Collective.
  PetscErrorCode Substep(double t, double dt);
  /// Stable substep from the current state: cfl sigma / c_max, c^2 = lambda rho0 / rho^2 (and the
  /// probe's contact stiffness). With cfl = 1 it is the reference step the CFL is measured in.
  PetscErrorCode StableStep(double cfl, double *dt) const;

  /// Accelerations at the current positions and time t (probe included). Collective.
  PetscErrorCode ComputeForces(double t);
  /// Elastic energy E and kinetic energy K [m_u um^2/us^2]. Collective.
  PetscErrorCode Energies(double *elastic, double *kinetic) const;
  /// Total linear momentum [m_u um/us]. Collective.
  PetscErrorCode Momentum(Vec3 *p) const;
  /// <|r_i - c|> over particles with c the centroid [um]. Collective.
  PetscErrorCode MeanRadius(double *r) const;

  std::vector<Vec3> &velocities() { return vel_; }
  const std::vector<Vec3> &accelerations() const { return acc_; }
  const std::vector<double> &densities() const { return rho_; }
  const MembraneCounters &counters() const { return count_; }
  const MembraneParams &params() const { return mp_; }
  bool at_rest() const { return rest_; }

private:
  PetscErrorCode KeepNeighbours();
  PetscErrorCode Densities();

  ParticleSet *ps_ = nullptr;
  MembraneParams mp_;
  Probe *probe_ = nullptr;
  double sigma_ = 1.0;
  NeighbourList nl_;
  std::vector<double> rho0_, rho_, lambda_, lambda_rest_, q_l_;
  std::vector<Vec3> vel_, acc_;
  Vec q_ = nullptr;
  bool have_acc_ = false, rest_ = false;
  double acc_time_ = 0.0;
  MembraneCounters count_;
};

} // namespace spamguv
