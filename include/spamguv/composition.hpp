// Composition dynamics on PETSc TS: Cahn-Hilliard (Eqs 16-17, 42) and Landau-Ginzburg with a
// composition-stat (Eqs 12-14, 41) on the assembled SPAM Laplacian L:
//   CH: dphi/dt = M* L mu,          LG: dphi/dt = -Gamma* mu - alpha,
//   mu = -kappa L phi + V*'(phi) + dC/dphi(H).
// One problem object serves every -ts_type: implicit (IFunction + exact IJacobian), IMEX (the
// stiff linear part implicit, the rest explicit) and explicit (RHSFunction).
#pragma once

#include <string>
#include <vector>

#include "spamguv/free_energy.hpp"
#include "spamguv/operators.hpp"

#include <petscts.h>

namespace spamguv {

enum class Dynamics { CahnHilliard, LandauGinzburg };
enum class CompositionStat { Feedback, Projection, None };
enum class Formulation { Auto, Implicit, Imex, Explicit };
enum class ChPreconditioner { Mixed, Factored, Assembled };
/// Roots of the factored CH preconditioner: from V*'' of each particle, or from its mean
enum class RootChoice { Local, Mean };
/// How -comp_ilu_target's raises share out the ILU levels of the two factors
enum class IluRaise { Both, Large };

struct CompositionParams {
  Dynamics dynamics = Dynamics::CahnHilliard;
  double mobility = 20.0;     ///< M* (Table 1) [um^4/us]
  double gamma = 2.0;         ///< Gamma* (Table 1) [um^2/us]
  CompositionStat stat = CompositionStat::Feedback;
  double stat_gain = 1.0;     ///< integral gain of the composition-stat: dalpha/dt = K (<phi> - <phi>_0) [1/us^2]
  /// CH linear solves: mixed (exact, through the sparse (phi, mu) block system), factored
  /// (shift (I - s L)^2 with two Laplacian-like solves) or assembled (-pc_type on the Jacobian)
  ChPreconditioner ch_pc = ChPreconditioner::Factored;
  /// local: P = shift (I - L S0)(I - S1 L) with the roots of each particle's V*''; mean: the
  /// constant roots of the mean of V*''
  RootChoice roots = RootChoice::Local;
  /// format of the Laplacian's copy for the products of the residual and the matrix-free
  /// Jacobian: false: L itself (AIJ, CSR), true: a sliced-ELLPACK copy (MATSELL)
  bool sell_products = true;
  Formulation formulation = Formulation::Auto;
  /// Newton stops once its last update is below this fraction of the TS error tolerance in the
  /// TS's weighted RMS norm (0: only the -snes_* tolerances)
  double newton_tol = 0.1;
  /// Norm of that test: false: weighted RMS (the TS's -ts_adapt_wnormtype 2), true: the largest
  /// weighted entry, so that no particle's phi is left unconverged
  bool newton_max_norm = false;
  /// Newton's initial guess (the TS's predictor, an extrapolation for BDF) is clipped to the
  /// range [min phi, max phi] of the last accepted state
  bool clip_guess = true;
  /// Newton's iterates are clipped to the range of the last accepted state widened by this
  /// fraction of its width (at least 1) on either side (negative: unbounded)
  double newton_bound = 0.1;
  /// A stage fails (SNES_DIVERGED_FUNCTION_DOMAIN, so the TS retries it with a smaller step) at
  /// the Newton iteration whose iterate is the newton_bound_its-th one that newton_bound clipped
  /// in the stage (0, the default: the stage fails only at -snes_max_it)
  int newton_bound_its = 0;
  double fault_nan_time = INFINITY; ///< fault injection for tests: R of particle 0 is NaN from this time on [us]
  /// The run stops when a step (other than the last, which meets the end time) would be smaller
  /// than this; negative: 1e-12 of -ts_max_time [us]
  double dt_min = -1.0;
  /// Factored CH preconditioner without -fact_pc_type: the large-root factor gets ILU while
  /// its largest root s0 gives s0 ||L||_inf below this, one BoomerAMG V-cycle above it; inf
  /// (the default, measured faster on every scene and N up to 64000): always ILU [-]
  double ilu_limit = INFINITY;
  /// Adaptive ILU fill of the factored preconditioner: the factors' ILU levels rise (as
  /// ilu_raise says) when GMRES needed more than this many iterations per Newton step over the
  /// last ilu_window solves (0: fixed levels) [-]
  PetscInt ilu_target = 15;
  /// Newton steps averaged by that rule (about one time step of BDF's 3-4 Newton steps) [-]
  PetscInt ilu_window = 4;
  /// Upper bound of the large-root factor's ILU level under that rule [-]
  PetscInt ilu_levels_max = 11;
  /// Both: each raise adds a level to both factors (small root's level = large root's - 2);
  /// large: each raise adds one to the large root's, every second one to the small root's
  /// (small root's level = (large root's - 1) / 2, rounded down)
  IluRaise ilu_raise = IluRaise::Large;

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
};

/// Clips x to [lo, hi]. With keep_sum the clipped-off amount is added back to every entry as
/// one constant, so that sum_i w_i x_i is unchanged (w: weights, nullptr for 1; the entries may
/// then lie that constant outside the range). *count: entries clipped, summed over the ranks.
PetscErrorCode ClipToRange(Vec x, PetscReal lo, PetscReal hi, bool keep_sum, PetscInt *count, Vec weights = nullptr);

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
                       const CompositionParams &cp, double area);
  /// Creates the TS with defaults (BDF, adaptive), reads -ts_* options and attaches the functions
  /// the chosen type needs. phi0 gives the layout and the initial mean for the composition-stat.
  PetscErrorCode CreateTS(Vec phi0, TS *ts);
  /// The particles moved: L (refilled in place, or a new matrix with a new pattern) and the
  /// curvature field (refilled in place) changed. Remakes what depends on them and, for a new
  /// pattern, gives ts the new Jacobian; the preconditioner is set up again at its next use.
  PetscErrorCode OperatorsChanged(Mat lap, Vec h, TS ts, Vec phi);
  /// ILU levels of the factored preconditioner's large-root (k = 0) and small-root (k = 1)
  /// factors in use, as raised by -comp_ilu_target
  PetscInt IluLevel(int k) const;
  /// Nonzeros (summed over the ranks) of the incomplete factorisation in use for factor k of
  /// the factored preconditioner; 0 when that factor has no ILU yet
  PetscErrorCode IluNonzeros(int k, PetscInt *nz) const;
  /// How many times -comp_ilu_target raised them
  PetscInt ilu_raises() const { return ilu_raise_; }
  /// For each raise, the Newton steps (counted over all solves) the rule had seen when it raised
  const std::vector<PetscInt> &ilu_raise_steps() const { return raise_steps_; }
  /// Particles whose value in Newton's initial guess was clipped (-comp_clip_guess), summed
  /// over the solves, and likewise for the iterates (-comp_newton_bound)
  PetscInt guess_clips() const { return clipped_; }
  PetscInt iterate_clips() const { return iterate_clipped_; }
  /// Stages failed by -comp_newton_bound_its
  PetscInt bound_failures() const { return bound_failures_; }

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

  Formulation formulation() const { return used_; }
  double alpha() const { return alpha_; }
  void set_alpha(double a) { alpha_ = a; }
  /// The composition-stat's reference mean <phi>_0 (from phi0 in CreateTS).
  double stat_reference() const { return mean0_; }
  /// Continues the composition-stat of a checkpointed run; call after CreateTS.
  void RestoreStat(double alpha, double mean0) {
    alpha_ = alpha;
    mean0_ = mean0;
  }
  const CompositionParams &params() const { return cp_; }
  const FreeEnergyParams &free_energy() const { return fe_; }
  Mat laplacian() const { return lap_; }
  PetscInt size() const { return n_; }
  /// Why ts stopped, with a remedy: the step fell below -comp_dt_min, or the TS's own reason
  /// (DivergenceAdvice; "" when it did not fail).
  std::string StopReason(TS ts) const;

  // TS callbacks
  static PetscErrorCode IFunctionImplicit(TS, PetscReal, Vec, Vec, Vec, void *);
  static PetscErrorCode IJacobianImplicit(TS, PetscReal, Vec, Vec, PetscReal, Mat, Mat, void *);
  static PetscErrorCode IFunctionImex(TS, PetscReal, Vec, Vec, Vec, void *);
  static PetscErrorCode IJacobianImex(TS, PetscReal, Vec, Vec, PetscReal, Mat, Mat, void *);
  static PetscErrorCode RHSFunctionImex(TS, PetscReal, Vec, Vec, void *);
  static PetscErrorCode RHSFunctionFull(TS, PetscReal, Vec, Vec, void *);
  static PetscErrorCode RHSJacobianFull(TS, PetscReal, Vec, Mat, Mat, void *);
  static PetscErrorCode PostStep(TS);
  static PetscErrorCode FiniteStage(TS, PetscReal, Vec, PetscBool *);
  static PetscErrorCode StepFloor(TS, PetscReal);
  // CH preconditioners: J = shift I - M* L B with B = diag(V*'') - kappa L (IMEX: -kappa L)
  static PetscErrorCode ChPcSetUp(PC);
  static PetscErrorCode ChPcApply(PC, Vec, Vec);
  // matrix-free CH IJacobian: y = shift x - M* L (V*'' x - kappa L x), two sparse products with L
  static PetscErrorCode ChJacobianMult(Mat, Vec, Vec);
  static PetscErrorCode ClipGuess(SNES, Vec, void *);
  static PetscErrorCode NewtonPostCheck(SNESLineSearch, Vec, Vec, Vec, PetscBool *, PetscBool *, void *);
  /// [min phi, max phi] of the TS's last accepted state
  PetscErrorCode StateRange(PetscReal *lo, PetscReal *hi) const;
  static PetscErrorCode NewtonConverged(SNES, PetscInt, PetscReal, PetscReal, PetscReal, SNESConvergedReason *, void *);

private:
  PetscErrorCode LocalTerms(Vec phi, Vec out, bool second) const; // V*' + dC/dphi, or V*''
  PetscErrorCode ExplicitPart(Vec phi, Vec r) const;              // R minus its stiff linear part
  PetscErrorCode StiffMatrix(Mat *k);                             // the linear part, as dR/dphi
  PetscErrorCode ProjectionCorrection(Mat pmat, Mat *amat);
  PetscErrorCode AttachFunctions(TS ts, Vec phi); // Jacobian and functions for the formulation used
  PetscErrorCode FillCoupling();                  // dC/dphi(H) from the curvature field

  const SpamSurface *surface_ = nullptr;
  FreeEnergyParams fe_;
  CompositionParams cp_;
  Mat lap_ = nullptr, lap2_ = nullptr, b_ = nullptr, jr_ = nullptr, jac_ = nullptr, stiff_ = nullptr;
  Mat lrc_ = nullptr, u_ = nullptr, v_ = nullptr; // rank-one correction of the projection
  Mat lap_sell_ = nullptr; // -comp_lap_format sell: the copy of L for products
  Mat Products() const { return lap_sell_ ? lap_sell_ : lap_; }
  PetscErrorCode RefreshProducts();
  Vec h_ = nullptr, coupling_ = nullptr, work_ = nullptr, work2_ = nullptr, res_ = nullptr, res2_ = nullptr;
  double weight_ = 1.0, alpha_ = 0.0, mean0_ = 0.0, shift_ = 1.0;
  TS ts_ = nullptr;      // the TS of NewtonConverged and ClipGuess (not owned)
  bool newton_clipped_ = false; // NewtonPostCheck clipped Newton's last iterate
  int clipped_its_ = 0;         // iterates of this Newton solve that NewtonPostCheck clipped
  PetscInt bound_failures_ = 0; // stages failed by -comp_newton_bound_its
  PetscInt clipped_ = 0, iterate_clipped_ = 0; // entries ClipGuess and NewtonPostCheck clipped (summed over ranks and solves)
  Vec newton_prev_ = nullptr;
  Mat shell_ = nullptr; // matrix-free CH IJacobian (factored and mixed preconditioners)
  Mat fact_ = nullptr;  // mixed: [[shift I, -M* L], [-B, I]] interleaved
  Mat factor_[2] = {nullptr, nullptr}; // factored: I - s_k L
  KSP inner_[2] = {nullptr, nullptr};  // the mixed (first only) or factored inner solvers
  KSP inner_ilu_ = nullptr;            // factored, automatic choice: ILU of the large-root factor
  bool large_ilu_ = false;             // it is in use (else inner_[0])
  bool user_large_pc_ = false;         // -fact_pc_type given: inner_[0] always
  double s_[2] = {0.0, 0.0};           // the factored P = shift (I - s_0 L)(I - s_1 L) in use (mean roots)
  double fact_shift_ = 1.0;
  bool local_in_use_ = false;         // P has local roots (else the mean's)
  Vec sv_[2] = {nullptr, nullptr};    // local roots: s_k of each particle in use
  PetscErrorCode SetUpInnerSolver(PC pc, const char prefix[], Mat a, KSP *ksp, bool incomplete);
  PetscErrorCode FactoredRoots(double s[2]) const;
  PetscErrorCode LocalFactors(PC pc);
  PetscErrorCode SetUpLargeRootSolver(PC pc, double s0);
  KSP LargeRootSolver() const { return large_ilu_ ? inner_ilu_ : inner_[0]; }
  // adaptive ILU fill: the levels in use are IluLevel(0) (large root) and IluLevel(1) (small root)
  KSP outer_ksp_ = nullptr;               // the SNES's KSP (owned by the TS)
  PetscInt ilu_raise_ = 0;                // levels added to both factors' defaults
  bool user_levels_[2] = {false, false};  // -fact_ilu_ / -fact_small_ levels given: kept as given
  bool set_sub_levels_[2] = {false, false}; // -fact_*_sub_pc_factor_levels set here (parallel)
  std::vector<PetscInt> its_window_;      // the last GMRES counts per Newton step (-comp_ilu_window)
  int its_count_ = 0;                     // entries of its_window_ filled since the last raise
  PetscInt newton_seen_ = 0;              // Newton steps the rule has seen
  std::vector<PetscInt> raise_steps_;     // newton_seen_ at each raise
  PetscErrorCode AdaptIluFill(PC pc);
  PetscErrorCode InnerSolveKeepingSum(KSP ksp, PetscScalar sx, Vec x, Vec y) const;
  PetscErrorCode InjectFault(PetscReal t, Vec r) const;
  PetscErrorCode WeightedSum(Vec x, PetscScalar *s) const; // sum_i w_i x_i
  PetscErrorCode UseWeights(Vec areas);                    // w from lumped areas (nullptr: 1)
  Vec rw_ = nullptr;           // relative weights w_i = W_i / mean W (nullptr: all 1)
  double total_weight_ = 0.0;  // sum_i w_i
  bool refactor_ = false;                // L changed since the factored P was made
  Vec mixed_x_ = nullptr, mixed_b_ = nullptr, d2v_ = nullptr;
  bool imex_b_ = false; // B = -kappa L (IMEX implicit part) rather than the full linearisation
  PetscErrorCode AssembleMixed();
  PetscInt n_ = 0;
  double dt_floor_ = 0.0;  // -comp_dt_min in effect
  std::string floor_note_; // set when StepFloor stopped the run
  Formulation used_ = Formulation::Implicit;
};

} // namespace spamguv
