// Composition dynamics on PETSc TS: the model of composition_model.hpp (Cahn-Hilliard or
// Landau-Ginzburg with a composition-stat on the SPAM Laplacian) wired to a TS of any -ts_type:
// implicit (IFunction + exact IJacobian, or a matrix-free one with a CH shell preconditioner),
// IMEX (the stiff linear part implicit, the rest explicit) and explicit (RHSFunction).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "spamguv/physics/thermal_noise.hpp"
#include "spamguv/solvers/ch_newton_pc.hpp"
#include "spamguv/timestepping/composition_model.hpp"
#include "spamguv/timestepping/imex_part.hpp"
#include "spamguv/timestepping/newton_guards.hpp"
#include "spamguv/timestepping/solver_params.hpp"
#include "spamguv/timestepping/step_control.hpp"
#include "spamguv/timestepping/ts_types.hpp"

#include <petscts.h>

namespace spamguv {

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

  /// Sets up the model (CompositionModel::Setup, with the same arguments) and what the TS
  /// wiring takes from it.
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
  /// The model the TS steps: R, mu, the energy, the total composition, alpha
  CompositionModel &model() { return model_; }
  const CompositionModel &model() const { return model_; }
  const CompositionParams &params() const { return model_.params(); }
  Formulation formulation() const { return formulation_; }
  /// Continues the composition-stat of a checkpointed run; call after CreateTS.
  void RestoreStat(double alpha, double mean0) {
    model_.set_alpha(alpha);
    model_.set_stat_reference(mean0);
  }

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
    return params().dynamics == Dynamics::CahnHilliard &&
           params().solver.ch_pc != ChPreconditioner::Assembled;
  }
  static PetscErrorCode ChPcSetUp(PC);
  static PetscErrorCode ChPcApply(PC, Vec, Vec);
  // matrix-free CH IJacobian: y = shift x - M* L (V*'' x - kappa L x), two sparse products with L
  static PetscErrorCode ChJacobianMult(Mat, Vec, Vec);

private:
  PetscErrorCode ModelChanged(); // the preconditioner, guards, range and noise follow the model
  PetscErrorCode ExplicitPart(Vec phi, Vec r) const; // R minus the IMEX implicit part K phi
  PetscErrorCode RelineariseImex(Vec phi);           // the linearised split's K at phi
  PetscErrorCode ProjectionCorrection(Mat pmat, Mat *amat);
  PetscErrorCode AttachFunctions(TS ts, Vec phi); // Jacobian and functions for the formulation used
  /// The formulation for the TS's type (ts_types.hpp), or a refusal naming -ts_type.
  PetscErrorCode ChooseFormulation(MPI_Comm comm, TSType type, TsTypeTraits *traits);
  /// Without -ts_dt, an explicit run starts at the stability limit of its linearisation at phi.
  PetscErrorCode ExplicitDefaultStep(TS ts, Vec phi);
  static PetscErrorCode ChPcView(PC, PetscViewer);
  // the thermal noise (composition_noise.cpp)
  PetscErrorCode SetUpNoise(); // noise_ for the particles' current weights and Laplacian
  PetscErrorCode CheckNoiseStepper(TS ts) const; // the TS can step the noise (fixed steps)

  CompositionModel model_;
  Formulation formulation_ = Formulation::Implicit;       // the formulation in use (from -ts_type)
  Vec res_ = nullptr, res2_ = nullptr;                    // the TS's function vectors
  Mat jac_ = nullptr;                                     // the Jacobian the TS holds (assembled)
  Mat lrc_ = nullptr, lrc_u_ = nullptr, lrc_v_ = nullptr; // rank-one correction of the projection
  Mat shell_ = nullptr; // matrix-free CH IJacobian (factored and mixed preconditioners)
  double shift_ = 1.0;  // the TS's shift at the last IJacobian
  Vec d2v_ = nullptr;   // V*'' at the linearisation point (IMEX: S), for the CH preconditioner
  Vec work_ = nullptr, work2_ = nullptr;
  ImexImplicitPart imex_;                         // the IMEX formulation's implicit part K
  std::unique_ptr<ChNewtonPreconditioner> ch_pc_; // the one -comp_ch_pc names (not assembled)
  NewtonGuards guards_; // Newton's guards on the stages of the TS made by CreateTS
  StepControl steps_;   // the checks around its steps and stages
  ThermalNoise noise_;
  Vec noise_unit_ = nullptr; // the step's noise increment for a unit step (nullptr: no noise)
};

} // namespace spamguv
