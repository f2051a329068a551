#include "spamguv/timestepping/coupled.hpp"

#include "spamguv/core/checks.hpp"

#include <cstdio>

namespace spamguv {

static const std::vector<std::string> kSplittingNames = {"lie", "strang"};
static const std::vector<std::string> kAdvectionNames = {"none", "seed"};

PetscErrorCode CouplingParams::SetFromOptions(MPI_Comm comm) {
  int split = (int)splitting, adv = (int)advection;
  char name[PETSC_MAX_PATH_LEN] = "";
  PetscBool set;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Coupling of membrane and composition", "spamguv");
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-couple_splitting",
                              "Splitting of membrane and composition: lie or strang",
                              kSplittingNames, &split, nullptr));
  PetscCall(OptionsEnumByName(
      PetscOptionsObject, "-couple_advection",
      "Advection u . grad phi (Eqs 41, 42): none (carried by the particles) or seed",
      kAdvectionNames, &adv, nullptr));
  PetscCall(PetscOptionsReal("-couple_dt", "Coupling interval while the membrane moves [us]",
                             nullptr, interval, &interval, nullptr));
  PetscCall(PetscOptionsReal("-couple_dt_rest", "Coupling interval while the membrane rests [us]",
                             nullptr, rest_interval, &rest_interval, nullptr));
  PetscCall(PetscOptionsString("-couple_file",
                               "CSV series of the membrane: time, mean radius, energies, probe",
                               nullptr, name, name, sizeof(name), &set));
  PetscOptionsEnd();
  splitting = (Splitting)split;
  advection = (Advection)adv;
  if (set) file = name;
  PetscFunctionReturn(0);
}

PetscErrorCode CouplingParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckPositive(comm, "-couple_dt", interval, "us"));
  PetscCall(CheckRange(comm, "-couple_dt_rest", rest_interval, interval, INFINITY, true, false,
                       "us (at least -couple_dt)"));
  PetscFunctionReturn(0);
}

CoupledStepper::~CoupledStepper() {
  MatDestroy(&grad_);
  if (fp_) fclose(fp_);
}

PetscErrorCode CoupledStepper::Record(double t, const Probe *probe) {
  double r, e, k;
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  if (cpl_.file.empty()) PetscFunctionReturn(0);
  PetscCall(mem_.MeanRadius(&r));
  PetscCall(mem_.Energies(&e, &k));
  PetscCallMPI(MPI_Comm_rank(ps_.comm(), &rank));
  if (rank) PetscFunctionReturn(0);
  if (!fp_) {
    fp_ = fopen(cpl_.file.c_str(), "w");
    PetscCheck(fp_, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot write %s (option -couple_file)",
               cpl_.file.c_str());
    fprintf(fp_, "time,mean_radius,elastic,kinetic,indentation,probe_force_x,substeps,at_rest\n");
  }
  fprintf(fp_, "%.6g,%.8g,%.6e,%.6e,%.6g,%.6e,%" PetscInt_FMT ",%d\n", t, r, e, k,
          probe ? probe->Indentation(t) : 0.0, probe ? probe->last_force_plus().x() : 0.0,
          mem_.counters().substeps, (int)mem_.at_rest());
  fflush(fp_);
  PetscFunctionReturn(0);
}

// The seed's advection term, added over the interval: phi_i += u_i . (grad phi)_i dt with
// u_i dt the particle's displacement.
PetscErrorCode CoupledStepper::Advect(Vec phi, const std::vector<Vec3> &x0) {
  Vec g;
  const PetscScalar *a;
  PetscScalar *p;
  PetscFunctionBeginUser;
  PetscCall(MatDestroy(&grad_)); // the pattern follows the particles
  PetscCall(surf_.AssembleGradient(&grad_));
  PetscCall(MatCreateVecs(grad_, nullptr, &g));
  PetscCall(MatMult(grad_, phi, g));
  PetscCall(VecGetArrayRead(g, &a));
  PetscCall(VecGetArray(phi, &p));
  for (PetscInt i = 0; i < ps_.owned(); ++i)
    p[i] += Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]).dot(ps_.Separation(x0[i], ps_.pos()[i]));
  PetscCall(VecRestoreArray(phi, &p));
  PetscCall(VecRestoreArrayRead(g, &a));
  PetscCall(VecDestroy(&g));
  PetscFunctionReturn(0);
}

PetscErrorCode CoupledStepper::MoveMembrane(double t0, double t1, TS ts, Vec phi, Mat *lap) {
  bool moved, changed;
  PetscFunctionBeginUser;
  std::vector<Vec3> x0;
  if (cpl_.advection == Advection::Seed)
    x0.assign(ps_.pos().begin(), ps_.pos().begin() + ps_.owned());
  PetscCall(mem_.SetComposition(phi));
  PetscCall(mem_.Advance(t0, t1, &moved));
  if (!moved) {
    ++count_.unchanged;
    PetscFunctionReturn(0);
  }
  PetscCall(surf_.Refresh(g_, cp_, &changed));
  if (changed || sp_.laplacian == LaplacianType::Corrected ||
      sp_.laplacian == LaplacianType::Cotangent) {
    Mat fresh;
    PetscCall(surf_.AssembleLaplacian(sp_.laplacian, &fresh));
    PetscCall(problem_.OperatorsChanged(fresh, surf_.curvature(), ts, phi));
    PetscCall(MatDestroy(lap));
    *lap = fresh;
    ++count_.remade;
  } else {
    PetscCall(surf_.RefillLaplacian(sp_.laplacian, *lap));
    PetscCall(problem_.OperatorsChanged(*lap, surf_.curvature(), ts, phi));
    ++count_.refills;
  }
  if (cpl_.advection == Advection::Seed) PetscCall(Advect(phi, x0));
  PetscFunctionReturn(0);
}

PetscErrorCode CoupledStepper::Solve(TS ts, Vec phi, Mat *lap, double tend, const Probe *probe) {
  PetscReal t, dt;
  double dt_keep = 0.0;
  PetscFunctionBeginUser;
  PetscCall(cpl_.Check(ps_.comm()));
  PetscCall(TSGetTime(ts, &t));
  PetscCall(Record(t, probe));
  const double t_indent = probe ? probe->params().start + probe->params().time : -1.0;
  bool indent_recorded = !probe;
  while (t < tend * (1 - 1e-12)) {
    PetscCall(PetscLogEventBegin(kEvents.coupled, 0, 0, 0, 0));
    const bool quiet = mem_.at_rest() && !(probe && probe->Moving(t, t + cpl_.interval));
    double t1 = std::min(tend, t + (quiet ? cpl_.rest_interval : cpl_.interval));
    if (!indent_recorded && t < t_indent && t1 > t_indent) t1 = t_indent;
    const double tm = cpl_.splitting == Splitting::Strang ? 0.5 * (t + t1) : t1;
    PetscCall(MoveMembrane(t, tm, ts, phi, lap));
    PetscCall(PetscLogEventEnd(kEvents.coupled, 0, 0, 0, 0));
    // the TS step was clipped to land on the interval end: start the next from the one before
    PetscCall(TSGetTimeStep(ts, &dt));
    dt_keep = std::max<double>(dt, 0.5 * dt_keep);
    PetscCall(TSSetTimeStep(ts, dt_keep));
    PetscCall(TSSetMaxTime(ts, t1));
    PetscCall(TSSolve(ts, phi));
    PetscCall(PetscLogEventBegin(kEvents.coupled, 0, 0, 0, 0));
    if (cpl_.splitting == Splitting::Strang) PetscCall(MoveMembrane(tm, t1, ts, phi, lap));
    PetscCall(PetscLogEventEnd(kEvents.coupled, 0, 0, 0, 0));
    t = t1;
    ++count_.intervals;
    PetscCall(Record(t, probe));
    if (!indent_recorded && t >= t_indent * (1 - 1e-12)) {
      PetscCall(mem_.MeanRadius(&r_indent_));
      indent_recorded = true;
    }
    TSConvergedReason reason;
    PetscCall(TSGetConvergedReason(ts, &reason));
    PetscCheck(reason >= 0, ps_.comm(), PETSC_ERR_NOT_CONVERGED,
               "The composition TS failed at t = %g us: %s", t, TSConvergedReasons[reason]);
  }
  PetscFunctionReturn(0);
}

} // namespace spamguv
