// -study tstypes: every type in PETSc's TSList on the scene's problem, adaptive at one tolerance,
// against a tight BDF reference. Each type ends in the right answer or in the refusal CreateTS
// gives it before the first step; anything else is a failure (docs/studies.md). Right: the error
// is at most the sum of the run's local tolerances, steps x tol (TSAdaptBasic bounds each step's
// local error by tol; on a contractive problem the global error is at most their sum, and a
// first-order scheme's global error grows as tol^(1/2), so a bound of a fixed multiple of tol
// would fail it at small tol), and below 1/10 of the change of phi over the run.
#include "spamguv/core/checks.hpp"
#include "spamguv/studies/scene_problem.hpp"
#include "spamguv/studies/study.hpp"
#include "spamguv/timestepping/ts_types.hpp"

#include <cstdio>

namespace spamguv {

PetscErrorCode RunTsTypesStudy(MPI_Comm comm) {
  std::vector<std::string> types;
  char ref_text[256] = "bdf:1e-8", out[PETSC_MAX_PATH_LEN] = "tstypes.csv";
  double tol = 1e-4, t_end = 10.0;
  PetscFunctionBeginUser;
  PetscCall(RegisteredTsTypes(&types));
  PetscCall(ReadStringList(comm, "-tt_types",
                           "TS types to run (default: every type in PETSc's TSList)", &types));
  PetscOptionsBegin(comm, nullptr, "TS type study", "spamguv");
  PetscCall(PetscOptionsReal("-tt_tol", "rtol = atol of every adaptive run [-]", nullptr, tol, &tol,
                             nullptr));
  PetscCall(PetscOptionsString("-tt_ref", "Reference scheme (NAME[/TYPE]:TOL or NAME[/TYPE]@DT)",
                               nullptr, ref_text, ref_text, sizeof(ref_text), nullptr));
  PetscCall(PetscOptionsString("-tt_file", "CSV file of the study", nullptr, out, out, sizeof(out),
                               nullptr));
  PetscOptionsEnd();
  PetscCall(CheckRange(comm, "-tt_tol", tol, 0.0, 1.0, false, false, ""));
  PetscCall(StudyEndTime(comm, t_end, &t_end));
  SchemeSpec ref;
  PetscCall(ParseScheme(comm, "-tt_ref", ref_text, &ref));

  SceneProblem sc;
  PetscCall(sc.Read(comm));
  PetscCall(sc.Build(comm));
  SchemeContext ctx = sc.Context(t_end);
  Vec phi_ref, phi;
  SchemeResult rr;
  double change;
  PetscCall(sc.Reference(comm, "-tt_ref", ref, ctx, &phi_ref, &rr, &change));
  PetscCall(VecDuplicate(sc.phi0, &phi));
  PetscCall(PetscPrintf(comm,
                        "TS types on N = %" PetscInt_FMT
                        ", %s to t = %g us at rtol = atol = %g; reference %s in %" PetscInt_FMT
                        " steps\n",
                        sc.ps.size(), sc.comp.dynamics == Dynamics::CahnHilliard ? "CH" : "LG",
                        t_end, tol, ref_text, rr.steps));
  PetscCall(PetscPrintf(comm, "%-16s %-9s %-9s %7s %7s %9s %11s %8s  %s\n", "type", "outcome",
                        "form", "steps", "reject", "wall [s]", "error", "err/tol", "reason"));
  FILE *csv = nullptr;
  PetscCall(PetscFOpen(comm, out, "w", &csv));
  PetscCall(PetscFPrintf(comm, csv, "type,outcome,formulation,steps,rejected,wall,error,reason\n"));
  char tbuf[64];
  std::snprintf(tbuf, sizeof(tbuf), "%.17g", tol);
  int failures = 0, rights = 0;
  for (const auto &type : types) {
    SchemeSpec spec;
    spec.text = spec.family = type;
    spec.value = tol;
    spec.options = {
        {"-ts_type", type}, {"-ts_adapt_type", "basic"}, {"-ts_rtol", tbuf}, {"-ts_atol", tbuf}};
    SchemeResult r;
    double err = NAN;
    PetscCall(RunScheme(ctx, spec, sc.phi0, phi, &r));
    if (r.ok) PetscCall(RelativeDistance(phi, phi_ref, &err));
    const bool right = r.ok && err <= r.steps * tol && err <= 0.1 * change;
    const char *outcome = right ? "right" : r.refused ? "refused" : r.ok ? "wrong" : "failed";
    failures += !right && !r.refused;
    rights += right;
    const std::string reason = r.ok ? "" : r.reason;
    PetscCall(PetscPrintf(comm, "%-16s %-9s %-9s %7d %7d %9.3f %11.3e %8.2f  %s\n", type.c_str(),
                          outcome, r.refused ? "-" : r.formulation.c_str(), (int)r.steps,
                          (int)r.rejections, r.wall, err, err / tol, reason.c_str()));
    std::string quoted = reason;
    for (auto &c : quoted)
      if (c == '"') c = '\'';
    PetscCall(PetscFPrintf(comm, csv, "%s,%s,%s,%d,%d,%.4f,%.6e,\"%s\"\n", type.c_str(), outcome,
                           r.formulation.c_str(), (int)r.steps, (int)r.rejections, r.wall, err,
                           quoted.c_str()));
  }
  PetscCall(PetscFClose(comm, csv));
  PetscCall(VecDestroy(&phi_ref));
  PetscCall(VecDestroy(&phi));
  PetscCall(PetscPrintf(comm,
                        "error: ||phi - phi_ref|| / ||phi_ref|| at t = %g us; right: error <= "
                        "steps x -tt_tol and <= 0.1 x "
                        "||phi_ref - phi0|| / ||phi_ref|| = %.3g. Table written to %s\n",
                        t_end, 0.1 * change, out));
  PetscCheck(!failures, comm, PETSC_ERR_NOT_CONVERGED,
             "%d TS type(s) neither gave the right answer nor refused (table above)", failures);
  PetscFunctionReturn(0);
}

} // namespace spamguv
