// Composition dynamics on PETSc TS: Cahn-Hilliard (Eqs 16-17, 42) and Landau-Ginzburg with a
// composition-stat (Eqs 12-14, 41) on the assembled SPAM Laplacian L:
//   CH: dphi/dt = M* L mu,          LG: dphi/dt = -Gamma* mu - alpha,
//   mu = -kappa L phi + V*'(phi) + dC/dphi(H).
// One problem object serves every -ts_type: implicit (IFunction + exact IJacobian), IMEX (the
// stiff linear part implicit, the rest explicit) and explicit (RHSFunction).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "spamguv/operators/operators.hpp"
#include "spamguv/physics/free_energy.hpp"
#include "spamguv/physics/thermal_noise.hpp"
#include "spamguv/solvers/ch_newton_pc.hpp"
#include "spamguv/timestepping/imex_part.hpp"
#include "spamguv/timestepping/newton_guards.hpp"
#include "spamguv/timestepping/solver_params.hpp"
#include "spamguv/timestepping/step_control.hpp"
#include "spamguv/timestepping/ts_types.hpp"

#include <petscts.h>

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

/// A scene's -ts_time_span (the times a run lands on exactly) sets the end time to its last entry;
/// a -ts_max_time given on the command line wins and cuts the span, and a restarted run's span
/// starts at its time. Call after TSSetFromOptions and after a restart has set the time.
PetscErrorCode FitTimeSpan(TS ts);

class CompositionProblem {
public:
  CompositionProblem() = default;
  CompositionProblem(const CompositionProblem &) = delete;
  CompositionProblem &operator=(const CompositionProblem &) = delete;
  ~CompositionProblem();

  /// lap: the run's Laplacian (referenced); h: curvature (nullptr when there is no coupling);
  /// area: membrane area A [um^2], so that each particle weighs A/N in the energy, unless the
  /// surface has lumped areas W (the cotangent Laplacian): then particle i weighs W_i in the
  /// energy and in the conserved composition sum_i W_i phi_i.
  PetscErrorCode Setup(const SpamSurface &surface, Mat lap, Vec h, const FreeEnergyParams &fe,
                       const CompositionParams &params, double area);
  /// Creates the TS with defaults (BDF, adaptive), reads -ts_* options and attaches the functions
  /// the chosen type needs. phi0 gives the layout and the initial mean for the composition-stat.
  PetscErrorCode CreateTS(Vec phi0, TS *ts);
  /// The particles moved: L (refilled in place, or a new matrix with a new pattern) and the
  /// curvature field (refilled in place) changed. Remakes what depends on them and, for a new
  /// pattern, gives ts the new Jacobian; the preconditioner is set up again at its next use.
  PetscErrorCode OperatorsChanged(Mat lap, Vec h, TS ts, Vec phi);
  /// Newton's guards (newton_guards.hpp): what they clipped and the stages they failed
  const NewtonGuards &newton_guards() const { return guards_; }
  /// The step and stage checks (step_control.hpp): landing times, range rejections, phi's range
  StepControl &steps() { return steps_; }
  const StepControl &steps() const { return steps_; }
  /// The physical range of phi (-comp_range_margin): the outer roots of V*'(phi) = -+max |dC/dphi|
  /// (the wells of V* without a coupling), widened by range_margin of the wells' separation.
  void PhysicalRange(double *lo, double *hi) const;

  PetscErrorCode ChemicalPotential(Vec phi, Vec mu) const;
  /// Full right-hand side R(phi) with the current alpha.
  PetscErrorCode RightHandSide(Vec phi, Vec r) const;
  /// dR/dphi assembled into j (created on first use, pattern reused afterwards).
  PetscErrorCode Linearisation(Vec phi, Mat *j);
  PetscErrorCode Energy(Vec phi, FreeEnergy *e) const;
  /// The conserved total composition sum_i w_i phi_i, with w_i = W_i / mean W (1 for equal
  /// weights); total_weight() = sum_i w_i (N for equal weights).
  PetscErrorCode TotalComposition(Vec phi, double *total) const;
  double total_weight() const { return total_weight_; }

  Formulation formulation() const { return formulation_; }
  double alpha() const { return alpha_; }
  void set_alpha(double a) { alpha_ = a; }
  /// The composition-stat's reference mean <phi>_0 (from phi0 in CreateTS).
  double stat_reference() const { return mean0_; }
  /// Continues the composition-stat of a checkpointed run; call after CreateTS.
  void RestoreStat(double alpha, double mean0) {
    alpha_ = alpha;
    mean0_ = mean0;
  }
  const CompositionParams &params() const { return params_; }
  const FreeEnergyParams &free_energy() const { return fe_; }
  Mat laplacian() const { return lap_; }
  PetscInt size() const { return n_; }

  // TS callbacks
  static PetscErrorCode IFunctionImplicit(TS, PetscReal, Vec, Vec, Vec, void *);
  static PetscErrorCode IJacobianImplicit(TS, PetscReal, Vec, Vec, PetscReal, Mat, Mat, void *);
  static PetscErrorCode IFunctionImex(TS, PetscReal, Vec, Vec, Vec, void *);
  static PetscErrorCode IJacobianImex(TS, PetscReal, Vec, Vec, PetscReal, Mat, Mat, void *);
  static PetscErrorCode RHSFunctionImex(TS, PetscReal, Vec, Vec, void *);
  static PetscErrorCode RHSFunctionFull(TS, PetscReal, Vec, Vec, void *);
  static PetscErrorCode RHSJacobianFull(TS, PetscReal, Vec, Mat, Mat, void *);
  static PetscErrorCode PreStep(TS);
  static PetscErrorCode PostStep(TS);
  static PetscErrorCode FiniteStage(TS, PetscReal, Vec, PetscBool *);
  static PetscErrorCode PreStage(TS, PetscReal);
  // CH preconditioners: J = shift I - M* L B with B = diag(V*'') - kappa L (IMEX: -kappa L)
  PetscErrorCode SetPcOperators(); // L and the weights to the CH preconditioner in use
  /// CH with a shell preconditioner (every -comp_ch_pc but assembled): the Jacobian is matrix-free
  bool ShellPc() const {
    return params_.dynamics == Dynamics::CahnHilliard &&
           params_.solver.ch_pc != ChPreconditioner::Assembled;
  }
  static PetscErrorCode ChPcSetUp(PC);
  static PetscErrorCode ChPcApply(PC, Vec, Vec);
  // matrix-free CH IJacobian: y = shift x - M* L (V*'' x - kappa L x), two sparse products with L
  static PetscErrorCode ChJacobianMult(Mat, Vec, Vec);

private:
  PetscErrorCode LocalTerms(Vec phi, Vec out, bool second) const; // V*' + dC/dphi, or V*''
  PetscErrorCode ExplicitPart(Vec phi, Vec r) const;              // R minus its stiff linear part
  PetscErrorCode ProjectionCorrection(Mat pmat, Mat *amat);
  PetscErrorCode AttachFunctions(TS ts, Vec phi); // Jacobian and functions for the formulation used
  /// The formulation for the TS's type (ts_types.hpp), or a refusal naming -ts_type.
  PetscErrorCode ChooseFormulation(MPI_Comm comm, TSType type, TsTypeTraits *traits);
  /// Without -ts_dt, an explicit run starts at the stability limit of its linearisation at phi.
  PetscErrorCode ExplicitDefaultStep(TS ts, Vec phi);
  PetscErrorCode FillCoupling(); // dC/dphi(H) from the curvature field

  const SpamSurface *surface_ = nullptr;
  FreeEnergyParams fe_;
  CompositionParams params_;
  Mat lap_ = nullptr;  // L (referenced)
  Mat dmu_ = nullptr;  // dmu/dphi = diag(V*'') - kappa L
  Mat drhs_ = nullptr; // the right-hand side's Jacobian: M* L dmu/dphi (CH), -Gamma* dmu/dphi (LG)
  Mat jac_ = nullptr;
  Mat lrc_ = nullptr, lrc_u_ = nullptr, lrc_v_ = nullptr; // rank-one correction of the projection
  Mat lap_sell_ = nullptr; // -comp_lap_format sell: the copy of L for products
  Mat Products() const { return lap_sell_ ? lap_sell_ : lap_; }
  PetscErrorCode RefreshProducts();
  Vec h_ = nullptr, coupling_ = nullptr, work_ = nullptr, work2_ = nullptr, res_ = nullptr,
      res2_ = nullptr;
  double weight_ = 1.0, alpha_ = 0.0, mean0_ = 0.0, shift_ = 1.0;
  NewtonGuards guards_;          // Newton's guards on the stages of the TS made by CreateTS
  StepControl steps_;            // the checks around its steps and stages
  PetscReal coupling_max_ = 0.0; // max_i |dC/dphi_i|
  ImexImplicitPart imex_;        // the IMEX formulation's implicit part K
  PetscErrorCode RelineariseImex(Vec phi); // the linearised split's implicit part at phi
  Mat shell_ = nullptr; // matrix-free CH IJacobian (factored and mixed preconditioners)
  std::unique_ptr<ChNewtonPreconditioner> ch_pc_; // the one -comp_ch_pc names (not assembled)
  static PetscErrorCode ChPcView(PC, PetscViewer);
  ThermalNoise noise_;
  Vec noise_unit_ = nullptr;   // the step's noise increment for a unit step (nullptr: no noise)
  PetscErrorCode SetUpNoise(); // noise_ for the particles' current weights and Laplacian
  PetscErrorCode CheckNoiseStepper(TS ts) const; // the TS can step the noise (fixed steps)
  PetscErrorCode WeightedSum(Vec x, PetscScalar *s) const; // sum_i w_i x_i
  PetscErrorCode UseWeights(Vec areas);                    // w from lumped areas (nullptr: 1)
  Vec rw_ = nullptr;          // relative weights w_i = W_i / mean W (nullptr: all 1)
  double total_weight_ = 0.0; // sum_i w_i
  Vec d2v_ = nullptr;         // V* at the linearisation point (IMEX: S), for the CH preconditioner
  PetscInt n_ = 0;
  Formulation formulation_ = Formulation::Implicit; // the formulation in use (from -ts_type)
};

} // namespace spamguv
