// What a composition TS checks around its steps and stages (step_control.hpp).
#include "spamguv/timestepping/step_control.hpp"

#include "spamguv/timestepping/monitor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace spamguv {

StepControl::~StepControl() {
  VecDestroy(&step_prev_);
}

PetscErrorCode StepControl::Attach(double dt_floor, bool check_range, bool range_on_stages,
                                   const std::string &formulation) {
  PetscFunctionBeginUser;
  dt_floor_ = dt_floor;
  check_range_ = check_range;
  range_on_stages_ = range_on_stages;
  formulation_ = formulation;
  floor_note_.clear();
  unclipped_dt_ = 0.0;
  range_rejections_ = step_range_rejections_ = 0;
  seen_lo_ = INFINITY;
  seen_hi_ = -INFINITY;
  PetscCall(VecDestroy(&step_prev_));
  PetscFunctionReturn(0);
}

PetscErrorCode StepControl::BeginStep(TS ts) {
  Vec u;
  PetscFunctionBeginUser;
  PetscCall(TSGetSolution(ts, &u));
  if (!step_prev_) PetscCall(VecDuplicate(u, &step_prev_));
  PetscCall(VecCopy(u, step_prev_));
  step_calls_ = function_calls_;
  step_range_rejections_ = range_rejections_;
  if (landing_) PetscCall(LandOnTime(ts));
  PetscFunctionReturn(0);
}

// Outputs fall on their times exactly, not on the first step after them. A fixed step is shortened
// once and restored in EndStep; an adaptive one is split evenly over the last two steps, so that
// the adaptor never sees a sliver (and BDF no extreme step ratio).
PetscErrorCode StepControl::LandOnTime(TS ts) {
  PetscReal t, dt;
  TSAdapt adapt;
  PetscBool fixed;
  PetscFunctionBeginUser;
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetAdapt(ts, &adapt));
  PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &fixed));
  const double target = landing_(t), left = target - t;
  if (!std::isfinite(target) || left <= 1e-12 * std::max(1.0, std::abs((double)t)))
    PetscFunctionReturn(0);
  if (t + dt >= target) {
    if (fixed) unclipped_dt_ = dt;
    PetscCall(TSSetTimeStep(ts, left));
  } else if (!fixed && t + 2 * dt > target) {
    PetscCall(TSSetTimeStep(ts, 0.5 * left));
  }
  PetscFunctionReturn(0);
}

// A step that leaves phi bitwise unchanged without one call of the formulation's function: the
// type stepped a function this formulation does not set (glee on an IFunction reports success so).
PetscErrorCode StepControl::CheckStepMoved(TS ts, Vec u, PetscReal t0, PetscReal t) const {
  PetscBool same;
  TSConvergedReason reason;
  PetscFunctionBeginUser;
  PetscCall(TSGetConvergedReason(ts, &reason));
  if (!step_prev_ || reason < 0)
    PetscFunctionReturn(0); // a failed step (the floor) ends the run unchanged
  PetscCall(VecEqual(u, step_prev_, &same));
  if (!same || function_calls_ > step_calls_) PetscFunctionReturn(0);
  TSType type;
  PetscCall(TSGetType(ts, &type));
  SETERRQ(PetscObjectComm((PetscObject)ts), PETSC_ERR_SUP,
          "-ts_type %s: the step from t = %g to %g us left phi unchanged without calling the "
          "function of -comp_formulation %s",
          type, (double)t0, (double)t, formulation_.c_str());
}

PetscErrorCode StepControl::EndStep(TS ts) {
  PetscReal t, t0;
  Vec u;
  PetscFunctionBeginUser;
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSGetPrevTime(ts, &t0));
  PetscCall(TSGetSolution(ts, &u));
  PetscCall(CheckStepMoved(ts, u, t0, t));
  if (unclipped_dt_ > 0) { // a fixed step went on after landing on an output time
    PetscCall(TSSetTimeStep(ts, unclipped_dt_));
    unclipped_dt_ = 0.0;
  }
  { // fixed steps: a stage rejected for its range was retried at a quarter of dt; stop instead
    TSAdapt adapt;
    PetscBool none;
    PetscCall(TSGetAdapt(ts, &adapt));
    PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &none));
    if (none && range_rejections_ > step_range_rejections_)
      PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_STEP_REJECTED));
  }
  PetscReal lo, hi;
  PetscCall(VecRange(u, &lo, &hi));
  seen_lo_ = std::min(seen_lo_, (double)lo);
  seen_hi_ = std::max(seen_hi_, (double)hi);
  PetscFunctionReturn(0);
}

// A stage with Inf or NaN (a failed linear solve, an explicit scheme past its limit), or outside
// the physical range, is outside the domain: TSAdapt rejects the step and retries with a smaller
// one instead of propagating it (an explicit scheme past its limit grows by orders of magnitude
// per stage, until its error norm overflows).
PetscErrorCode StepControl::AcceptStage(Vec y, PetscBool *accept) {
  PetscReal norm;
  PetscFunctionBeginUser;
  PetscCall(VecNorm(y, NORM_INFINITY, &norm)); // VecRange skips NaN
  *accept = PetscIsInfOrNanReal(norm) ? PETSC_FALSE : PETSC_TRUE;
  // rosw and irk pass stage increments or stacked stages here, not states
  if (*accept && check_range_ && range_on_stages_) {
    PetscReal lo, hi;
    PetscCall(VecRange(y, &lo, &hi));
    if (lo < range_lo_ || hi > range_hi_) {
      *accept = PETSC_FALSE;
      ++range_rejections_;
    }
  }
  PetscFunctionReturn(0);
}

// Before every stage, retries included: a step below -comp_dt_min (unless it is the last one,
// which meets the end time) stops the run with the reason, instead of crawling on ever smaller
// steps towards a time the solver cannot pass.
PetscErrorCode StepControl::CheckFloor(TS ts) {
  PetscReal t, dt, tmax;
  PetscFunctionBeginUser;
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetMaxTime(ts, &tmax));
  if (dt < dt_floor_ && t + dt < tmax - dt_floor_ && floor_note_.empty()) {
    char note[512];
    std::snprintf(note, sizeof(note),
                  "TS stopped: the step fell to %.3g us at t = %.10g us, below -comp_dt_min = "
                  "%.3g us, so the solver cannot pass this time (every larger step was rejected: "
                  "a non-finite or singular state?). Remedy: check the last outputs and the "
                  "monitor file; a smaller -comp_dt_min only allows smaller steps",
                  (double)dt, (double)t, dt_floor_);
    floor_note_ = note;
    PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_STEP_REJECTED));
  }
  PetscFunctionReturn(0);
}

std::string StepControl::StopReason(TS ts) const {
  if (!floor_note_.empty()) return floor_note_;
  std::string s;
  if (range_rejections_ > 0) {
    char buf[256];
    std::snprintf(
        buf, sizeof(buf),
        "phi left the physical range [%.4g, %.4g] (-comp_range_margin) in %d stage(s) or step(s). ",
        range_lo_, range_hi_, (int)range_rejections_);
    s = buf;
  }
  return s + DivergenceAdvice(ts);
}

} // namespace spamguv
