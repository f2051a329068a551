// The settings of how a composition run is solved, apart from what it solves: the CH linear and
// Newton solves (ChSolverParams), the TS formulation and its step guards (StepperParams), and the
// fault injection the robustness tests use (FaultInjection). Each reads its own options and checks
// them; docs/theory.md 7.3 says why each setting is what it is.
#pragma once

#include <petscvec.h>

#include <cmath>
#include <string>

namespace spamguv {

enum class Formulation { Auto, Implicit, Imex, Explicit };
enum class ChPreconditioner { Mixed, Factored, Assembled, Hessian };
/// The IMEX splitting's implicit part: the linearisation at the start of each step
/// (linearised), or the linearisation with V*'' = S constant (stabilised)
enum class ImexSplit { Linearised, Stabilised };
/// The -comp_formulation value of f.
const std::string &FormulationName(Formulation f);

/// How a CH stage's Newton iteration and its linear solves work (-comp_ch_pc, -ch_factor_*,
/// -comp_lap_format, -comp_newton_*, -comp_clip_guess).
struct ChSolverParams {
  /// factored (P = shift (I - L S0)(I - S1 L); ch_preconditioner.hpp), hessian
  /// (ch_schur_preconditioner.hpp), mixed (exact (phi, mu) block solve) or assembled (-pc_type)
  ChPreconditioner ch_pc = ChPreconditioner::Factored;
  /// A factor I - S L of the factored preconditioner gets one AMG V-cycle instead of ILU when
  /// max s ||L||_inf is above this (its eigenvalues lie in [1, 1 + max s ||L||_inf]) [-]
  double factor_amg_above = INFINITY;
  /// The Hessian preconditioner keeps beta >= -min V*'' / kappa, so that its Hessian factor is
  /// positive definite (docs/theory.md 7.3)
  bool hessian_definite = true;
  /// Both factors of the Hessian preconditioner by two V-cycles of PCMG on one multigrid
  /// hierarchy of K, made once per operator (SurfaceHierarchy); false: one BoomerAMG V-cycle on
  /// K + alpha W and ILU on the Hessian factor (options/parts/ch-hessian-ilu.opts)
  bool hessian_hierarchy = true;
  /// With hessian_definite, beta >= -lambda_min(H, W) / kappa + sqrt(shift / (M kappa)), the
  /// pencil's smallest eigenvalue estimated at every stage, instead of -min V*'' / kappa
  bool hessian_spectral = true;
  /// The Laplacian's copy for the products of the residual and the matrix-free Jacobian: false:
  /// L itself (AIJ, CSR), true: a sliced-ELLPACK copy (MATSELL)
  bool sell_products = true;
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

  /// ch: the dynamics is Cahn-Hilliard (the preconditioner's options are read only then, or
  /// under -help).
  PetscErrorCode SetFromOptions(MPI_Comm comm, bool ch);
  PetscErrorCode Check(MPI_Comm comm) const;
};

/// How the TS steps a composition run and which steps it refuses (-comp_formulation,
/// -comp_dt_min, -comp_range_margin, -comp_imex_*).
struct StepperParams {
  Formulation formulation = Formulation::Auto;
  /// The run stops when a step (other than the last, which meets the end time) would be smaller
  /// than this; negative: 1e-12 of -ts_max_time [us]
  double dt_min = -1.0;
  /// Physical range of phi: the interval outside which V*' + dC/dphi points back at every particle
  /// (the wells of V* without a coupling), widened by this fraction of the wells' separation on
  /// either side ([-1.5, 1.5] for the Landau potential without a coupling). A stage or step
  /// outside it is rejected (retried with a smaller step); negative: only non-finite values are [-]
  double range_margin = 0.25;
  /// Stabilisation S of the IMEX splitting: the implicit part is the linear operator of the
  /// potential V*'' = S (CH: -M* kappa L^2 + M* S L, LG: Gamma* (kappa L - S)), the explicit part
  /// the rest. Negative: S = max(0, max_i V*''(phi_i)) of the initial state; 0: unstabilised [-]
  double imex_stab = -1.0;
  ImexSplit imex_split = ImexSplit::Linearised;

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
};

/// A fault the robustness tests inject to see a failing run fail cleanly (-test_fault_nan_time).
struct FaultInjection {
  double nan_time = INFINITY; ///< R of particle 0 is NaN from this time on (inf: never) [us]

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
  /// The hook the model calls on each right-hand side r at time t: injects the fault when due
  PetscErrorCode Apply(PetscReal t, Vec r) const;
};

} // namespace spamguv
