// Time-integration schemes as study entries: a scheme is written NAME[/SUBTYPE][:TOL | @DT]
// (adaptive with rtol = atol = TOL, or fixed steps of DT us). RunScheme advances one scheme from a
// given initial state with a fresh CompositionProblem and a fresh TS and records what it cost; a
// scheme that fails or blows up is recorded with its reason, not raised.
//
// Names: beuler, cn, bdf (order 2), bdf1..bdf6, arkimex (the IMEX split), arkimexfi (arkimex fully
// implicit), rosw, rk, euler, and seed (= euler@1e-4, the seed paper's scheme). SUBTYPE selects
// -ts_arkimex_type, -ts_rosw_type or -ts_rk_type (e.g. rk/3bs:1e-3, arkimex/2c@0.01).
#pragma once

#include "spamguv/geometry/geometry.hpp"
#include "spamguv/operators/curvature.hpp"
#include "spamguv/physics/initial.hpp"
#include "spamguv/timestepping/composition.hpp"

#include <string>
#include <utility>
#include <vector>

namespace spamguv {

using OptionList = std::vector<std::pair<std::string, std::string>>;

struct SchemeSpec {
  std::string text;   ///< as given
  std::string family; ///< NAME[/SUBTYPE], with " fixed" for fixed steps
  OptionList options; ///< the -ts_* options the scheme sets for its run
  Formulation formulation = Formulation::Auto;
  bool fixed = false; ///< fixed steps (value = dt [us]) or adaptive (value = rtol = atol)
  double value = 0.0;
  int design_order = 0; ///< the scheme's classical order (0: unknown)
  /// Fixed-step BDF of order k >= 3: the run starts with steps of dt^(k/2) (in us) growing by
  /// kStartupRatio to dt, so that the start-up at lower orders (PETSc's BDF raises the order
  /// one step at a time from BDF1) errs by O(dt^k) and not O(dt^2). 0: no start-up.
  double startup_dt = 0.0;
};
/// Step ratio of that start-up (variable-step BDF3 and BDF4 are zero-stable below it).
constexpr double kStartupRatio = 1.2;

/// Parses one scheme; an unknown name or malformed entry fails naming opt and the known names.
PetscErrorCode ParseScheme(MPI_Comm comm, const char opt[], const std::string &text,
                           SchemeSpec *spec);
/// Adds tight nonlinear and linear solver tolerances to spec (temporal convergence: the solver
/// error stays below the truncation error).
void TightSolves(SchemeSpec *spec);
/// The same scheme with fixed steps of dt.
PetscErrorCode FixedStepScheme(MPI_Comm comm, const char opt[], const std::string &name, double dt,
                               SchemeSpec *spec);

struct SchemeResult {
  bool ok = false;
  std::string reason;      ///< TS converged reason, or the error that stopped the run
  std::string formulation; ///< -comp_formulation the run used
  bool refused = false;    ///< CreateTS refused the -ts_type before the first step
  double t_final = 0.0, wall = 0.0, cpu = 0.0; ///< wall and process CPU time of TSSolve [s]
  PetscInt steps = 0, rejections = 0, newton = 0, krylov = 0;
  FreeEnergy energy{};
};

/// What every run of a study shares: the membrane, its Laplacian and curvature, the parameters.
struct SchemeContext {
  const SpamSurface *surface = nullptr;
  Mat lap = nullptr;
  Vec h = nullptr;
  FreeEnergyParams fe;
  CompositionParams comp;
  double area = 0.0;
  double t_end = 1.0;  ///< end time [us]
  double blowup = 1e3; ///< max |phi| bound of the blow-up check
  PetscInt max_steps = 100000000;
};

/// Advances spec from phi0 (unchanged) to ctx.t_end into phi. The scheme's options are set for the
/// run only; options that were set before are restored.
PetscErrorCode RunScheme(const SchemeContext &ctx, const SchemeSpec &spec, Vec phi0, Vec phi,
                         SchemeResult *result);

/// The largest stable fixed step of the explicit scheme name (e.g. euler, rk/4), by bisection in
/// [lo, hi]: a step dt is unstable when `steps` steps from phi0 blow up past ctx.blowup. Fails
/// unless lo is stable and hi unstable. *dt is the midpoint of the final bracket; *width its
/// relative width.
PetscErrorCode ObservedStabilityLimit(SchemeContext ctx, const std::string &name, Vec phi0,
                                      double lo, double hi, PetscInt steps, int iterations,
                                      double *dt, double *width);

/// Relative L2 distance ||a - b|| / ||b||.
PetscErrorCode RelativeDistance(Vec a, Vec b, double *d);

} // namespace spamguv
