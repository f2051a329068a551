// -study workprecision: error at the end time against a tight reference versus cost, per scheme.
#include "spamguv/core/checks.hpp"
#include "spamguv/studies/scene_problem.hpp"
#include "spamguv/studies/study.hpp"

#include <cstdio>

namespace spamguv {

/// Reads a comma-separated list of strings (at most 64 entries).
PetscErrorCode ReadStringList(MPI_Comm comm, const char opt[], const char text[],
                              std::vector<std::string> *list) {
  char *items[64];
  PetscInt n = 64;
  PetscBool set;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Study lists", "spamguv");
  PetscCall(PetscOptionsStringArray(opt, text, nullptr, items, &n, &set));
  PetscOptionsEnd();
  if (!set) PetscFunctionReturn(0);
  list->clear();
  for (PetscInt k = 0; k < n; ++k) {
    list->push_back(items[k]);
    PetscCall(PetscFree(items[k]));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode StudyEndTime(MPI_Comm comm, double fallback, double *t_end) {
  PetscReal t = fallback;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-ts_max_time", &t, nullptr));
  PetscCall(CheckPositive(comm, "-ts_max_time", t, "us"));
  *t_end = t;
  PetscFunctionReturn(0);
}

PetscErrorCode RunWorkPrecisionStudy(MPI_Comm comm) {
  std::vector<std::string> names = {"bdf:1e-3",       "bdf:1e-4",    "bdf:1e-5",   "arkimexfi:1e-3",
                                    "arkimexfi:1e-4", "rk/3bs:1e-3", "rk/3bs:1e-5"};
  char ref_text[256] = "bdf:1e-8", out[PETSC_MAX_PATH_LEN] = "workprecision.csv";
  double blowup = 1e3, t_end = 10.0;
  PetscFunctionBeginUser;
  PetscCall(ReadStringList(comm, "-wp_schemes",
                           "Schemes, NAME[/TYPE]:TOL (adaptive, rtol = atol = TOL) or "
                           "NAME[/TYPE]@DT (fixed steps) or seed",
                           &names));
  PetscOptionsBegin(comm, nullptr, "Work-precision study", "spamguv");
  PetscCall(PetscOptionsString("-wp_ref", "Reference scheme (same syntax as -wp_schemes)", nullptr,
                               ref_text, ref_text, sizeof(ref_text), nullptr));
  PetscCall(PetscOptionsString("-wp_file", "CSV file of the study", nullptr, out, out, sizeof(out),
                               nullptr));
  PetscCall(PetscOptionsReal("-wp_blowup",
                             "A run stops as blown up when max |phi| exceeds this [-]", nullptr,
                             blowup, &blowup, nullptr));
  PetscOptionsEnd();
  PetscCall(CheckPositive(comm, "-wp_blowup", blowup, ""));
  PetscCall(StudyEndTime(comm, t_end, &t_end));
  SchemeSpec ref;
  std::vector<SchemeSpec> specs(names.size());
  PetscCall(ParseScheme(comm, "-wp_ref", ref_text, &ref));
  for (size_t k = 0; k < names.size(); ++k)
    PetscCall(ParseScheme(comm, "-wp_schemes", names[k], &specs[k]));

  SceneProblem sc;
  PetscCall(sc.Read(comm));
  PetscCall(sc.Build(comm));
  SchemeContext ctx = sc.Context(t_end);
  ctx.blowup = blowup;
  Vec phi_ref, phi;
  PetscCall(VecDuplicate(sc.phi0, &phi_ref));
  PetscCall(VecDuplicate(sc.phi0, &phi));
  PetscCall(PetscPrintf(comm,
                        "Work-precision study: N = %" PetscInt_FMT
                        ", sigma = %g um, Laplacian %s, %s, end time %g us\n",
                        sc.ps.size(), sc.sp.sigma, LaplacianNames()[(int)sc.sp.laplacian].c_str(),
                        sc.comp.dynamics == Dynamics::CahnHilliard ? "CH" : "LG", t_end));
  SchemeResult rr;
  PetscCall(PetscLogEventBegin(kEvents.study, 0, 0, 0, 0));
  PetscCall(RunScheme(ctx, ref, sc.phi0, phi_ref, &rr));
  PetscCall(PetscLogEventEnd(kEvents.study, 0, 0, 0, 0));
  PetscCheck(rr.ok, comm, PETSC_ERR_NOT_CONVERGED, "The reference %s (option -wp_ref) failed: %s",
             ref_text, rr.reason.c_str());
  PetscCall(PetscPrintf(comm,
                        "reference %s: %" PetscInt_FMT " steps, %" PetscInt_FMT
                        " rejected, %.2f s wall, %.2f s cpu, free energy %.10g\n",
                        ref_text, rr.steps, rr.rejections, rr.wall, rr.cpu, rr.energy.total()));
  FILE *csv = nullptr;
  PetscCall(PetscFOpen(comm, out, "w", &csv));
  PetscCall(PetscFPrintf(comm, csv,
                         "scheme,family,mode,parameter,design_order,status,t_final,phi_error,"
                         "energy_error,wall,cpu,steps,rejections,newton,krylov,reason\n"));
  PetscCall(PetscFPrintf(comm, csv, "%s,reference,%s,%g,%d,ok,%g,0,0,%.4f,%.4f,%d,%d,%d,%d,%s\n",
                         ref_text, ref.fixed ? "fixed" : "adaptive", ref.value, ref.design_order,
                         rr.t_final, rr.wall, rr.cpu, (int)rr.steps, (int)rr.rejections,
                         (int)rr.newton, (int)rr.krylov, rr.reason.c_str()));
  PetscCall(PetscPrintf(comm, "%-22s %-6s %11s %11s %9s %9s %8s %6s %8s %9s  %s\n", "scheme",
                        "status", "phi error", "energy err", "wall [s]", "cpu [s]", "steps", "rej",
                        "newton", "krylov", "reason"));
  for (const auto &s : specs) {
    SchemeResult r;
    double ephi = NAN, een = NAN;
    PetscCall(PetscLogEventBegin(kEvents.study, 0, 0, 0, 0));
    PetscCall(RunScheme(ctx, s, sc.phi0, phi, &r));
    PetscCall(PetscLogEventEnd(kEvents.study, 0, 0, 0, 0));
    if (r.ok) {
      PetscCall(RelativeDistance(phi, phi_ref, &ephi));
      een = std::abs(r.energy.total() - rr.energy.total()) / std::abs(rr.energy.total());
    }
    PetscCall(PetscPrintf(comm, "%-22s %-6s %11.3e %11.3e %9.3f %9.3f %8d %6d %8d %9d  %s\n",
                          s.text.c_str(), r.ok ? "ok" : "FAILED", ephi, een, r.wall, r.cpu,
                          (int)r.steps, (int)r.rejections, (int)r.newton, (int)r.krylov,
                          r.ok ? "" : r.reason.c_str()));
    std::string reason = r.reason;
    for (auto &c : reason)
      if (c == ',') c = ';';
    PetscCall(PetscFPrintf(comm, csv, "%s,%s,%s,%g,%d,%s,%g,%.6e,%.6e,%.4f,%.4f,%d,%d,%d,%d,%s\n",
                           s.text.c_str(), s.family.c_str(), s.fixed ? "fixed" : "adaptive",
                           s.value, s.design_order, r.ok ? "ok" : "failed", r.t_final, ephi, een,
                           r.wall, r.cpu, (int)r.steps, (int)r.rejections, (int)r.newton,
                           (int)r.krylov, reason.c_str()));
  }
  PetscCall(PetscFClose(comm, csv));
  PetscCall(PetscPrintf(comm,
                        "phi error: ||phi - phi_ref|| / ||phi_ref|| at t = %g us; energy err: |E - "
                        "E_ref| / |E_ref|. Table written to %s\n",
                        t_end, out));
  PetscCall(VecDestroy(&phi_ref));
  PetscCall(VecDestroy(&phi));
  PetscFunctionReturn(0);
}

} // namespace spamguv
