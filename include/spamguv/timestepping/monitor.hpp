// Time-series monitor of a composition run: free energy and its parts, total composition and its
// drift, min/max phi, steps, rejections, Newton and Krylov iterations; a progress line with the
// simulated time and an ETA. The CSV is written to FILE.partial and renamed at the end, so a
// failing run leaves an earlier FILE as it was.
#pragma once

#include "spamguv/timestepping/composition.hpp"

#include <cstdio>

namespace spamguv {

struct MonitorParams {
  std::string file = "spamguv_monitor.csv"; ///< CSV time series ("" for none)
  double progress_interval = 5.0;           ///< wall seconds between progress lines (0: none) [s]
  PetscInt every = 1;                       ///< write every this many steps [-]
  double blowup = 1e3; ///< stop when max |phi| exceeds this, or phi is not finite (0: never) [-]
  PetscErrorCode SetFromOptions(MPI_Comm comm);
};

/// What the monitor accumulates over a run, kept in checkpoints so a restart continues it.
struct MonitorState {
  double total0 = 0.0,
         scale = 1.0;     ///< total composition of phi0 and sum |phi0|, the drift's references [-]
  PetscInt increases = 0; ///< free-energy increases between accepted steps [-]
  double worst_increase = 0.0; ///< largest relative increase [-]
  PetscInt rejections = 0, newton_its = 0,
           krylov_its = 0; ///< TS counts since the start of the run [-]
  double wall = 0.0;       ///< wall time since the start of the run [s]
};
/// Blow-up check of an explicit (or failing) run: when max |phi| > bound or phi holds Inf/NaN it
/// prints the step, the time, the value and a remedy, and stops TSSolve with
/// TS_DIVERGED_STEP_REJECTED. *blown (false at the start of a run) is set on the first blow-up,
/// which alone is reported.
PetscErrorCode CheckBlowUp(TS ts, PetscInt step, PetscReal t, Vec u, double bound, bool *blown);
struct BlowUpState {
  double bound = 1e3; ///< as -mon_blowup
  bool blown = false;
};
/// A TS monitor that runs CheckBlowUp alone (for runs without the full monitor); state must outlive
/// the TS.
PetscErrorCode AttachBlowUpCheck(TS ts, BlowUpState *state);
/// One line naming a TS's converged reason and a remedy when it diverged ("" otherwise).
std::string DivergenceAdvice(TS ts);

class CompositionMonitor {
public:
  CompositionMonitor(CompositionProblem &problem, const MonitorParams &mp)
      : problem_(problem), mp_(mp) {}
  ~CompositionMonitor();
  /// resume: the state of a checkpointed run, whose CSV rows before its step are kept and whose
  /// counts continue; nullptr for a new run.
  PetscErrorCode Attach(TS ts, Vec phi0, const MonitorState *resume = nullptr, PetscInt step = 0);
  /// Closes and renames the series; call after a successful TSSolve.
  PetscErrorCode Finish();
  static PetscErrorCode Callback(TS ts, PetscInt step, PetscReal t, Vec u, void *ctx);

  double initial_total() const { return total0_; }
  double total_scale() const { return scale_; }
  PetscInt energy_increases() const { return increases_; }
  double largest_increase() const { return worst_increase_; }
  FreeEnergy last_energy() const { return last_; }
  /// The state at the last monitor call, as a checkpoint keeps it.
  MonitorState state() const { return state_; }
  /// Puts the rows written so far on disk (before a checkpoint, so a restart finds them).
  void Flush() const {
    if (fp_) fflush(fp_);
  }
  bool blew_up() const { return blown_; }

private:
  CompositionProblem &problem_;
  MonitorParams mp_;
  FILE *fp_ = nullptr;
  double total0_ = 0.0, scale_ = 1.0, wall0_ = 0.0, last_progress_ = 0.0, tmax_ = 0.0, t0_ = 0.0;
  FreeEnergy last_{};
  bool have_last_ = false, blown_ = false;
  PetscInt increases_ = 0;
  double worst_increase_ = 0.0;
  MonitorState base_, state_; // the counts before this run segment, and at the last call
};

} // namespace spamguv
