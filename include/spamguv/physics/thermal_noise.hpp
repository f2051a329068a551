// Thermal noise of the composition dynamics (docs/theory.md, "Thermal fluctuations"): the
// increment over one step that meets the discrete fluctuation-dissipation theorem for the energy
// E = sum_i W_i V*(phi_i) + kappa/2 phi^T K phi with K = -W L symmetric.
//   CH (conserved): eta = sqrt(2 kT M* dt) W^-1 D xi, D D^T = K, one deviate per edge of K;
//   LG:             eta_i = sqrt(2 kT Gamma* dt / W_i) xi_i, the W-mean removed under projection.
// The deviates come from a counter-based generator keyed by (seed, step, edge or particle), so the
// increments do not depend on the number of ranks.
#pragma once

#include <cstdint>
#include <vector>

#include <petscmat.h>

namespace spamguv {

struct NoiseParams {
  double kT = 0.0;   ///< k_B T in units of zeta^2/2 (docs/theory.md); 0: no noise [-]
  PetscInt seed = 1; ///< seed of the generator [-]
  bool on() const { return kT > 0; }
  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
};

/// A standard normal deviate keyed by (seed, stream, index) (Box-Muller on two hashed uniforms).
double GaussianDeviate(std::uint64_t seed, std::uint64_t stream, std::uint64_t index);

class ThermalNoise {
public:
  /// Conserved noise on the edges of K = -diag(areas) L: W L must be symmetric (the cotangent
  /// Laplacian) with K_ij <= 0 off the diagonal (non-negative edge weights). Collective.
  PetscErrorCode SetupConserved(Mat lap, Vec areas, double kT, double mobility, std::uint64_t seed);
  /// Non-conserved noise per particle; project: remove its W-weighted mean (composition-stat
  /// projection). Collective.
  PetscErrorCode SetupLocal(Vec areas, double kT, double gamma, bool project, std::uint64_t seed);
  /// The increment over step number step of length dt [us] into eta (the layout of areas).
  PetscErrorCode Increment(PetscInt step, double dt, Vec eta) const;

private:
  bool conserved_ = false, project_ = false;
  double strength_ = 0.0; // 2 kT M* (conserved) or 2 kT Gamma*
  std::uint64_t seed_ = 1;
  PetscInt n_ = 0, start_ = 0;          // global size and first owned row
  std::vector<PetscInt> row_, col_;     // owned rows' edges, CSR with global columns
  std::vector<double> root_, inv_area_; // sqrt(-K_ij) per edge, 1 / W_i per owned row
  std::vector<double> area_;            // W_i per owned row (the projection)
  double total_area_ = 0.0;
};

} // namespace spamguv
