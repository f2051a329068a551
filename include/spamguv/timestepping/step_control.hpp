// What a composition TS checks around its steps and stages, whatever the model: steps that land
// on the output times, the step floor (-comp_dt_min), stages outside the physical range
// (-comp_range_margin) or not finite, and steps that did not move phi. The model's callbacks
// call it (composition.hpp); it holds no physics, only the physical range it is given.
#pragma once

#include <functional>
#include <string>

#include <petscts.h>

namespace spamguv {

class StepControl {
public:
  StepControl() = default;
  StepControl(const StepControl &) = delete;
  StepControl &operator=(const StepControl &) = delete;
  ~StepControl();

  /// Starts the bookkeeping of a new TS: dt_floor > 0 stops a run whose step falls below it
  /// (CheckFloor, called before each stage); check_range rejects stages outside the physical range,
  /// and range_on_stages says that the type passes states (not increments) to the domain check;
  /// formulation names the TS formulation in the error of a step that did not move.
  PetscErrorCode Attach(double dt_floor, bool check_range, bool range_on_stages,
                        const std::string &formulation);
  /// The physical range of phi, [lo, hi] (the model's, after every change of the curvature)
  void SetRange(double lo, double hi) {
    range_lo_ = lo;
    range_hi_ = hi;
  }
  /// Steps are shortened to land exactly on the time next(t) returns after t (the next output;
  /// INFINITY: none). An adaptive run also halves the step before, so that no sliver is left.
  void SetLandingTimes(std::function<double(double)> next) { landing_ = std::move(next); }
  /// One call of the formulation's function (a step without one did not step this formulation)
  void CountCall() const { ++function_calls_; }

  /// The TS's pre-step: keeps the state and the counters, and shortens the step to land on time
  PetscErrorCode BeginStep(TS ts);
  /// The TS's post-step: refuses a step that did not move, restores a fixed step shortened to
  /// land, stops fixed steps retried for their range, and records phi's range
  PetscErrorCode EndStep(TS ts);
  /// The TS's domain check of a stage y: finite, and within the physical range
  PetscErrorCode AcceptStage(Vec y, PetscBool *accept);
  /// The TS's pre-stage: stops the run when the step falls below the floor
  PetscErrorCode CheckFloor(TS ts);

  /// Stages and steps rejected for leaving the physical range
  PetscInt range_rejections() const { return range_rejections_; }
  /// The smallest and largest phi of the accepted steps so far
  double seen_min() const { return seen_lo_; }
  double seen_max() const { return seen_hi_; }
  /// Why ts stopped, with a remedy: the step floor, the range, or the TS's own reason ("" when it
  /// did not fail)
  std::string StopReason(TS ts) const;

private:
  PetscErrorCode LandOnTime(TS ts);
  PetscErrorCode CheckStepMoved(TS ts, Vec u, PetscReal t0, PetscReal t) const;

  std::function<double(double)> landing_; // SetLandingTimes
  std::string formulation_;               // the TS formulation's name, for errors
  double range_lo_ = -INFINITY, range_hi_ = INFINITY;
  bool check_range_ = false, range_on_stages_ = true;
  double dt_floor_ = 0.0;     // -comp_dt_min in effect
  std::string floor_note_;    // set when the floor stopped the run
  double unclipped_dt_ = 0.0; // a fixed step shortened to land on a time (0: none)
  Vec step_prev_ = nullptr;   // the state before the step: a step must change it
  mutable PetscInt function_calls_ = 0;
  PetscInt step_calls_ = 0;                         // function_calls_ at the start of the step
  PetscInt range_rejections_ = 0;                   // stages and steps outside the physical range
  PetscInt step_range_rejections_ = 0;              // range_rejections_ at the start of the step
  double seen_lo_ = INFINITY, seen_hi_ = -INFINITY; // phi range over the accepted steps
};

} // namespace spamguv
