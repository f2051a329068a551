// -study temporal: observed orders of fixed-step schemes against a fine reference.
#include "spamguv/core/checks.hpp"
#include "spamguv/studies/scene_problem.hpp"
#include "spamguv/studies/study.hpp"

#include <cstdio>

namespace spamguv {

void TightSolves(SchemeSpec *spec) {
  for (const char *o : {"-snes_rtol", "-snes_atol", "-ksp_rtol"})
    spec->options.push_back({o, std::string(o) == "-snes_rtol"   ? "1e-12"
                                : std::string(o) == "-snes_atol" ? "1e-13"
                                                                 : "1e-6"});
}

PetscErrorCode RunTemporalStudy(MPI_Comm comm) {
  std::vector<std::string> names = {"beuler",      "cn",          "bdf2",
                                    "bdf3",        "bdf4",        "arkimexfi/2c",
                                    "arkimexfi/3", "arkimexfi/4", "rosw/ra34pw2"};
  PetscReal dts[16] = {0.4, 0.2, 0.1, 0.05};
  PetscInt ndt = 16;
  PetscBool set;
  char ref_text[256] = "rk/5dp:1e-13", out[PETSC_MAX_PATH_LEN] = "temporal.csv";
  double t_end = 4.0;
  PetscFunctionBeginUser;
  PetscCall(ReadStringList(comm, "-tc_schemes", "Schemes NAME[/TYPE] run at the fixed steps -tc_dt",
                           &names));
  PetscOptionsBegin(comm, nullptr, "Temporal convergence study", "spamguv");
  PetscCall(PetscOptionsRealArray("-tc_dt", "Fixed steps, coarse to fine [us]", nullptr, dts, &ndt,
                                  &set));
  if (!set) ndt = 4;
  PetscCall(PetscOptionsString("-tc_ref", "Reference scheme (NAME[/TYPE]:TOL or NAME[/TYPE]@DT)",
                               nullptr, ref_text, ref_text, sizeof(ref_text), nullptr));
  PetscCall(PetscOptionsString("-tc_file", "CSV file of the study", nullptr, out, out, sizeof(out),
                               nullptr));
  PetscOptionsEnd();
  PetscCheck(ndt >= 2, comm, PETSC_ERR_USER_INPUT, "Option -tc_dt needs at least 2 steps");
  for (PetscInt k = 0; k < ndt; ++k)
    PetscCall(CheckPositive(comm, "-tc_dt", dts[k], "us"));
  PetscCall(StudyEndTime(comm, t_end, &t_end));
  SchemeSpec ref;
  PetscCall(ParseScheme(comm, "-tc_ref", ref_text, &ref));
  std::vector<std::vector<SchemeSpec>> specs(names.size(), std::vector<SchemeSpec>(ndt));
  for (size_t q = 0; q < names.size(); ++q)
    for (PetscInt k = 0; k < ndt; ++k) {
      PetscCall(FixedStepScheme(comm, "-tc_schemes", names[q], dts[k], &specs[q][k]));
      TightSolves(&specs[q][k]);
    }

  SceneProblem sc;
  PetscCall(sc.Read(comm));
  PetscCall(sc.Build(comm));
  SchemeContext ctx = sc.Context(t_end);
  Vec phi_ref, phi;
  SchemeResult rr;
  double change;
  PetscCall(sc.Reference(comm, "-tc_ref", ref, ctx, &phi_ref, &rr, &change));
  PetscCall(VecDuplicate(sc.phi0, &phi));
  PetscCall(PetscPrintf(comm,
                        "Temporal convergence: N = %" PetscInt_FMT
                        ", %s, end time %g us; reference %s in %" PetscInt_FMT
                        " steps (||phi(T) - phi0|| / ||phi(T)|| = %.3e)\n",
                        sc.ps.size(), sc.comp.dynamics == Dynamics::CahnHilliard ? "CH" : "LG",
                        t_end, ref_text, rr.steps, change));
  FILE *csv = nullptr;
  PetscCall(PetscFOpen(comm, out, "w", &csv));
  PetscCall(PetscFPrintf(
      comm, csv,
      "scheme,design_order,dt,status,phi_error,observed_order,wall,steps,newton,krylov\n"));
  PetscCall(PetscPrintf(comm, "%-18s %6s", "scheme", "design"));
  for (PetscInt k = 0; k < ndt; ++k)
    PetscCall(PetscPrintf(comm, "   dt=%-8.4g", dts[k]));
  PetscCall(PetscPrintf(comm, "   observed orders\n"));
  for (size_t q = 0; q < names.size(); ++q) {
    std::vector<double> err(ndt, NAN);
    for (PetscInt k = 0; k < ndt; ++k) {
      SchemeResult r;
      PetscCall(RunScheme(ctx, specs[q][k], sc.phi0, phi, &r));
      if (r.ok) PetscCall(RelativeDistance(phi, phi_ref, &err[k]));
      const double rate =
          k > 0 ? std::log(err[k - 1] / err[k]) / std::log(dts[k - 1] / dts[k]) : NAN;
      PetscCall(PetscFPrintf(comm, csv, "%s,%d,%g,%s,%.6e,%.4f,%.4f,%d,%d,%d\n", names[q].c_str(),
                             specs[q][k].design_order, dts[k], r.ok ? "ok" : "failed", err[k], rate,
                             r.wall, (int)r.steps, (int)r.newton, (int)r.krylov));
    }
    PetscCall(PetscPrintf(comm, "%-18s %6d", names[q].c_str(), specs[q][0].design_order));
    for (PetscInt k = 0; k < ndt; ++k)
      PetscCall(PetscPrintf(comm, "   %-11.3e", err[k]));
    PetscCall(PetscPrintf(comm, "  "));
    for (PetscInt k = 1; k < ndt; ++k)
      PetscCall(PetscPrintf(comm, " %5.2f",
                            std::log(err[k - 1] / err[k]) / std::log(dts[k - 1] / dts[k])));
    PetscCall(PetscPrintf(comm, "\n"));
  }
  PetscCall(PetscFClose(comm, csv));
  PetscCall(PetscPrintf(
      comm, "errors: ||phi - phi_ref|| / ||phi_ref|| at t = %g us. Table written to %s\n", t_end,
      out));
  PetscCall(VecDestroy(&phi_ref));
  PetscCall(VecDestroy(&phi));
  PetscFunctionReturn(0);
}

} // namespace spamguv
