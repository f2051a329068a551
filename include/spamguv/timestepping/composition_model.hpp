// The composition model on the assembled SPAM Laplacian L, without any time stepping:
//   CH: dphi/dt = M* L mu (Eqs 16-17, 42),   LG: dphi/dt = -Gamma* mu - alpha (Eqs 12-14, 41),
//   mu = -kappa L phi + V*'(phi) + dC/dphi(H),
// with its linearisation, its free energy and the conserved total composition. The TS wiring
// (composition.hpp) steps it.
#pragma once

#include "spamguv/operators/operators.hpp"
#include "spamguv/physics/free_energy.hpp"
#include "spamguv/physics/thermal_noise.hpp"
#include "spamguv/timestepping/solver_params.hpp"

#include <petscmat.h>

namespace spamguv {

enum class Dynamics { CahnHilliard, LandauGinzburg };
enum class CompositionStat { Feedback, Projection, None };

struct CompositionParams {
  Dynamics dynamics = Dynamics::CahnHilliard;
  double mobility = 20.0; ///< M* (Table 1) [um^4/us]
  double gamma = 2.0;     ///< Gamma* (Table 1) [um^2/us]
  CompositionStat stat = CompositionStat::Projection;
  double stat_gain =
      1.0; ///< integral gain of the composition-stat: dalpha/dt = K (<phi> - <phi>_0) [1/us^2]
  NoiseParams noise;     ///< thermal noise (-comp_noise_kT; thermal_noise.hpp)
  ChSolverParams solver; ///< how the CH stages are solved (solver_params.hpp)
  StepperParams stepper; ///< the TS formulation and its step guards (solver_params.hpp)
  FaultInjection fault;  ///< the robustness tests' injected fault (solver_params.hpp)

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
};

class CompositionModel {
public:
  CompositionModel() = default;
  CompositionModel(const CompositionModel &) = delete;
  CompositionModel &operator=(const CompositionModel &) = delete;
  ~CompositionModel();

  /// lap: the run's Laplacian (referenced); h: curvature (nullptr when there is no coupling);
  /// area: membrane area A [um^2], so that each particle weighs A/N in the energy, unless the
  /// surface has lumped areas W (the cotangent Laplacian): then particle i weighs W_i in the
  /// energy and in the conserved composition sum_i W_i phi_i.
  PetscErrorCode Setup(const SpamSurface &surface, Mat lap, Vec h, const FreeEnergyParams &fe,
                       const CompositionParams &params, double area);
  /// The particles moved: L (refilled in place, or lap, a new matrix with a new pattern) and the
  /// curvature field (refilled in place) changed; the weights and dC/dphi follow them.
  PetscErrorCode OperatorsChanged(Mat lap);

  PetscErrorCode ChemicalPotential(Vec phi, Vec mu) const;
  /// Full right-hand side R(phi) with the current alpha.
  PetscErrorCode RightHandSide(Vec phi, Vec r) const;
  /// dR/dphi assembled into j (created on first use, pattern reused afterwards): CH M* L B, LG
  /// -Gamma* B, with B = diag(V*'') - kappa L; the projection's rank-one part is not in it.
  PetscErrorCode Linearisation(Vec phi, Mat *j);
  /// B^T w at the last Linearisation (w: the relative weights): the projection's rank-one column
  PetscErrorCode ProjectionColumn(Vec v) const;
  /// V*' + dC/dphi (second: V*'') at each particle
  PetscErrorCode LocalTerms(Vec phi, Vec out, bool second) const;
  PetscErrorCode Energy(Vec phi, FreeEnergy *e) const;
  /// The conserved total composition sum_i w_i phi_i, with w_i = W_i / mean W (1 for equal
  /// weights); total_weight() = sum_i w_i (N for equal weights).
  PetscErrorCode TotalComposition(Vec phi, double *total) const;
  PetscErrorCode WeightedSum(Vec x, PetscScalar *s) const; // sum_i w_i x_i
  double total_weight() const { return total_weight_; }
  /// The relative weights w_i (nullptr: all 1) and the mean weight W [um^2]
  Vec relative_weights() const { return rw_; }
  double weight() const { return weight_; }
  /// The physical range of phi (-comp_range_margin): the outer roots of V*'(phi) = -+max |dC/dphi|
  /// (the wells of V* without a coupling), widened by range_margin of the wells' separation.
  void PhysicalRange(double *lo, double *hi) const;

  /// The composition-stat: alpha (Eq 41) and its reference mean <phi>_0
  double alpha() const { return alpha_; }
  void set_alpha(double a) { alpha_ = a; }
  double stat_reference() const { return mean0_; }
  void set_stat_reference(double mean0) { mean0_ = mean0; }

  const CompositionParams &params() const { return params_; }
  const FreeEnergyParams &free_energy() const { return fe_; }
  Mat laplacian() const { return lap_; }
  /// L for products: its SELL copy (-comp_lap_format sell) or L itself
  Mat products() const { return lap_sell_ ? lap_sell_ : lap_; }
  Vec curvature() const { return h_; }
  PetscInt size() const { return n_; }

private:
  PetscErrorCode FillCoupling();        // dC/dphi(H) from the curvature field
  PetscErrorCode UseWeights(Vec areas); // w from lumped areas (nullptr: 1)
  PetscErrorCode RefreshProducts();     // the SELL copy of L

  const SpamSurface *surface_ = nullptr;
  FreeEnergyParams fe_;
  CompositionParams params_;
  PetscInt n_ = 0;
  Mat lap_ = nullptr;      // L (referenced)
  Mat lap_sell_ = nullptr; // -comp_lap_format sell: the copy of L for products
  Mat dmu_ = nullptr;      // dmu/dphi = diag(V*'') - kappa L
  Mat drhs_ = nullptr; // the right-hand side's Jacobian: M* L dmu/dphi (CH), -Gamma* dmu/dphi (LG)
  Vec h_ = nullptr, coupling_ = nullptr; // H (referenced) and dC/dphi(H)
  PetscReal coupling_max_ = 0.0;         // max_i |dC/dphi_i|
  Vec rw_ = nullptr;                     // relative weights w_i = W_i / mean W (nullptr: all 1)
  double weight_ = 1.0;                  // mean particle weight W [um^2]
  double total_weight_ = 0.0;            // sum_i w_i
  double alpha_ = 0.0, mean0_ = 0.0;     // the composition-stat's alpha and <phi>_0
  Vec d2v_ = nullptr;                    // V*'' at the last Linearisation
  Vec work_ = nullptr, work2_ = nullptr;
};

} // namespace spamguv
