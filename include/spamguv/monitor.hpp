// Time-series monitor of a composition run: free energy and its parts, total composition and its
// drift, min/max phi, steps, rejections, Newton and Krylov iterations; a progress line with the
// simulated time and an ETA. The CSV is written to FILE.partial and renamed at the end, so a
// failing run leaves an earlier FILE as it was.
#pragma once

#include "spamguv/composition.hpp"

#include <cstdio>

namespace spamguv {

struct MonitorParams {
  std::string file = "spamguv_monitor.csv"; ///< CSV time series ("" for none)
  double progress_interval = 5.0;           ///< wall seconds between progress lines (0: none) [s]
  PetscInt every = 1;                       ///< write every this many steps [-]
  PetscErrorCode SetFromOptions(MPI_Comm comm);
};

/// What the monitor accumulates over a run, kept in checkpoints so a restart continues it.
struct MonitorState {
  double total0 = 0.0, scale = 1.0; ///< total composition of phi0 and sum |phi0|, the drift's references [-]
  PetscInt increases = 0;           ///< free-energy increases between accepted steps [-]
  double worst_increase = 0.0;      ///< largest relative increase [-]
};

class CompositionMonitor {
public:
  CompositionMonitor(CompositionProblem &problem, const MonitorParams &mp) : problem_(problem), mp_(mp) {}
  ~CompositionMonitor();
  PetscErrorCode Attach(TS ts, Vec phi0);
  /// Closes and renames the series; call after a successful TSSolve.
  PetscErrorCode Finish();
  static PetscErrorCode Callback(TS ts, PetscInt step, PetscReal t, Vec u, void *ctx);

  double initial_total() const { return total0_; }
  double total_scale() const { return scale_; }
  PetscInt energy_increases() const { return increases_; }
  double largest_increase() const { return worst_increase_; }
  FreeEnergy last_energy() const { return last_; }
  MonitorState state() const { return {total0_, scale_, increases_, worst_increase_}; }
  /// Continues the counters of a checkpointed run; call after Attach.
  void Restore(const MonitorState &s);

private:
  CompositionProblem &problem_;
  MonitorParams mp_;
  FILE *fp_ = nullptr;
  double total0_ = 0.0, scale_ = 1.0, wall0_ = 0.0, last_progress_ = 0.0, tmax_ = 0.0;
  FreeEnergy last_{};
  bool have_last_ = false;
  PetscInt increases_ = 0;
  double worst_increase_ = 0.0;
};

} // namespace spamguv
