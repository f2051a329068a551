// The Landau free energy of the seed in its scaled form (Eqs 4, 6, 7, 11, 15, 46):
//   E*[phi] = int dA [ kappa/2 |grad phi|^2 + V*(phi) + C(phi, H) ],
// whose variational derivative is the scaled chemical potential (Eq 13 times 2/zeta^2)
//   mu* = -kappa lap phi + V*'(phi) + dC/dphi.
#pragma once

#include "spamguv/core/common.hpp"

namespace spamguv {

enum class Potential { Landau, Quartic };
enum class Coupling { None, Quadratic, Linear };

struct FreeEnergyParams {
  Potential potential = Potential::Landau;
  double a_star = 0.2; ///< demixing strength a* = b* of V* = a*(phi^n/n - phi^m/m) (Eq 15) [1/um^2]
  PetscInt n = 10, m = 2; ///< exponents of the Landau potential, n > m >= 1 [-]
  double rho_s = 1.0;     ///< quartic well height: rho_s (c - c_a)^2 (c_b - c)^2 [1/um^2]
  double c_alpha = -1.0, c_beta = 1.0; ///< quartic well minima [-]
  double kappa = 1.0;                  ///< gradient coefficient (1 in the seed's scaled form) [-]
  Coupling coupling = Coupling::Quadratic;
  double lambda_star = 8.0; ///< curvature coupling Lambda* (quadratic: [-], linear: [1/um])

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;

  /// Local potential V*(phi), its first and second derivatives.
  double V(double phi) const;
  double dV(double phi) const;
  double d2V(double phi) const;
  /// The minima of V*: -1 and 1 (Landau), c_alpha and c_beta (quartic).
  void Wells(double *lo, double *hi) const {
    *lo = potential == Potential::Landau ? -1.0 : c_alpha;
    *hi = potential == Potential::Landau ? 1.0 : c_beta;
  }
  /// Coupling density C(phi, H) and dC/dphi (linear in phi for both forms).
  double C(double phi, double h) const;
  double dC(double h) const;
};

/// Parts of the scaled free energy [um^0, i.e. per unit of zeta^2/2].
struct FreeEnergy {
  double mixing =
      0.0; ///< int kappa/2 |grad phi|^2, as -kappa/2 phi.(L phi) with the run's Laplacian
  double demixing = 0.0; ///< int V*(phi)
  double coupling = 0.0; ///< int C(phi, H)
  double total() const { return mixing + demixing + coupling; }
  double seed_eq46 = 0.0; ///< the seed's plotted quantity, Eq 46: sum_j |grad phi_j|^2 + V*_j +
                          ///< Lambda* phi_j H_j^2
};

} // namespace spamguv
