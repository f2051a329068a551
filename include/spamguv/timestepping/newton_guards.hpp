// Newton's guards for the stage equations of a composition problem (docs/theory.md 7.3): the
// initial guess clipped to the last accepted state's range, the iterates bounded and kept at that
// state's conserved sum, and the convergence test on the size of Newton's update.
#pragma once

#include "spamguv/timestepping/solver_params.hpp"

#include <petscts.h>

namespace spamguv {

/// Clips x to [lo, hi]. With keep_sum the clipped-off amount is added back to every entry as
/// one constant, so that sum_i w_i x_i is unchanged (w: weights, nullptr for 1; the entries may
/// then lie that constant outside the range). *count: entries clipped, summed over the ranks.
PetscErrorCode ClipToRange(Vec x, PetscReal lo, PetscReal hi, bool keep_sum, PetscInt *count,
                           Vec weights = nullptr);

class NewtonGuards {
public:
  NewtonGuards() = default;
  NewtonGuards(const NewtonGuards &) = delete;
  NewtonGuards &operator=(const NewtonGuards &) = delete;
  ~NewtonGuards();

  /// conserve: every stage keeps sum_i w_i phi_i of the last accepted state (Cahn-Hilliard);
  /// weights: w_i (referenced; nullptr: all 1), total_weight: sum_i w_i.
  void SetConservation(bool conserve, Vec weights, double total_weight);
  /// A step moves each particle by up to reach sqrt(dt) beyond the last state's range (the
  /// thermal noise increment of the step; 0 without noise).
  void SetNoiseReach(PetscReal reach) { noise_reach_ = reach; }
  /// The stages' physical range (docs/theory.md 7.3): Newton's iterates are never bounded
  /// inside it. lo > hi: none.
  void SetPhysicalRange(PetscReal lo, PetscReal hi) {
    phys_lo_ = lo;
    phys_hi_ = hi;
  }
  /// Installs the guards that params asks for on the SNES of ts. solves_states: the stage
  /// unknowns are states (not increments), so that the guess and iterates can be bounded.
  PetscErrorCode Attach(TS ts, const ChSolverParams &params, bool solves_states);

  /// Particles whose value in Newton's initial guess was clipped (-comp_clip_guess), summed
  /// over the solves, and likewise for the iterates (-comp_newton_bound)
  PetscInt guess_clips() const { return guess_clipped_; }
  PetscInt iterate_clips() const { return iterate_clipped_; }
  /// Stages failed by -comp_newton_bound_its
  PetscInt bound_failures() const { return bound_failures_; }

private:
  /// [min phi, max phi] of the TS's last accepted state, widened by the step's noise reach
  PetscErrorCode StateRange(PetscReal *lo, PetscReal *hi) const;
  static PetscErrorCode ClipGuess(SNES, Vec, void *);
  static PetscErrorCode PostCheck(SNESLineSearch, Vec, Vec, Vec, PetscBool *, PetscBool *, void *);
  static PetscErrorCode Converged(SNES, PetscInt, PetscReal, PetscReal, PetscReal,
                                  SNESConvergedReason *, void *);

  ChSolverParams params_;
  TS ts_ = nullptr;                          // the TS whose stages are solved (not owned)
  bool conserve_ = false;                    // keep the weighted sum of the last state
  Vec weights_ = nullptr;                    // w_i (not owned; nullptr: all 1)
  double total_weight_ = 0.0;                // sum_i w_i
  PetscReal noise_reach_ = 0.0;              // SetNoiseReach
  PetscReal phys_lo_ = 1.0, phys_hi_ = -1.0; // SetPhysicalRange (empty: none)
  bool last_clipped_ = false;                // PostCheck clipped Newton's last iterate
  int clipped_its_ = 0;                      // iterates of this Newton solve that PostCheck clipped
  PetscInt guess_clipped_ = 0;   // entries ClipGuess clipped (summed over ranks and solves)
  PetscInt iterate_clipped_ = 0; // entries PostCheck clipped (likewise)
  PetscInt bound_failures_ = 0;  // stages failed by -comp_newton_bound_its
  Vec prev_ = nullptr;           // Newton's previous iterate
};

} // namespace spamguv
