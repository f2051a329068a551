// A composition run: build the vesicle and operators the scene needs (the curvature only with a
// coupling), set phi0 (or read it from a checkpoint), advance with TS (and, when the scene moves
// the membrane, with membrane substeps and probes between TS steps) while writing the output
// series and checkpoints, report.
#include "spamguv/app/run_scene.hpp"
#include "spamguv/geometry/triangulation.hpp"
#include "spamguv/io/checkpoint.hpp"
#include "spamguv/io/compare_state.hpp"
#include "spamguv/physics/initial.hpp"
#include "spamguv/studies/scene_problem.hpp"
#include "spamguv/timestepping/coupled.hpp"

namespace spamguv {

// Pearson correlation of two fields over all particles.
static PetscErrorCode Correlation(Vec a, Vec b, double *r) {
  const PetscScalar *x, *y;
  PetscInt nl, n;
  double loc[5] = {0, 0, 0, 0, 0}, g[5];
  PetscFunctionBeginUser;
  PetscCall(VecGetLocalSize(a, &nl));
  PetscCall(VecGetSize(a, &n));
  PetscCall(VecGetArrayRead(a, &x));
  PetscCall(VecGetArrayRead(b, &y));
  for (PetscInt i = 0; i < nl; ++i) {
    loc[0] += x[i];
    loc[1] += y[i];
    loc[2] += x[i] * x[i];
    loc[3] += y[i] * y[i];
    loc[4] += x[i] * y[i];
  }
  PetscCall(VecRestoreArrayRead(a, &x));
  PetscCall(VecRestoreArrayRead(b, &y));
  PetscCallMPI(MPIU_Allreduce(loc, g, 5, MPI_DOUBLE, MPI_SUM, PetscObjectComm((PetscObject)a)));
  const double mx = g[0] / n, my = g[1] / n, cxy = g[4] / n - mx * my, vx = g[2] / n - mx * mx,
               vy = g[3] / n - my * my;
  *r = vx > 0 && vy > 0 ? cxy / std::sqrt(vx * vy) : 0.0;
  PetscFunctionReturn(0);
}

// The run's parameters beside the options database, for the provenance of its files.
// The header's one line of what the run solves, from the options in use (not the scene's text).
static std::string RunDescription(const SceneSpec &scene, const FreeEnergyParams &fe,
                                  const CompositionParams &comp, bool probe, TS ts) {
  char buf[512];
  std::string d;
  if (comp.dynamics == Dynamics::CahnHilliard)
    std::snprintf(buf, sizeof(buf), "Cahn-Hilliard (M* = %g)", comp.mobility);
  else
    std::snprintf(buf, sizeof(buf), "Landau-Ginzburg (Gamma* = %g, composition-stat %s)",
                  comp.gamma,
                  comp.stat == CompositionStat::Projection ? "projection"
                  : comp.stat == CompositionStat::Feedback ? "feedback"
                                                           : "none");
  d = buf;
  if (fe.potential == Potential::Landau)
    std::snprintf(buf, sizeof(buf),
                  ", Landau potential a* = %g, n = %" PetscInt_FMT ", m = %" PetscInt_FMT,
                  fe.a_star, fe.n, fe.m);
  else
    std::snprintf(buf, sizeof(buf), ", quartic potential rho_s = %g, c in [%g, %g]", fe.rho_s,
                  fe.c_alpha, fe.c_beta);
  d += buf;
  std::snprintf(buf, sizeof(buf), ", kappa = %g", fe.kappa);
  d += buf;
  if (fe.coupling == Coupling::None)
    d += ", no curvature coupling";
  else {
    std::snprintf(buf, sizeof(buf), ", %s coupling Lambda* = %g",
                  fe.coupling == Coupling::Quadratic ? "quadratic" : "linear", fe.lambda_star);
    d += buf;
  }
  if (comp.noise.on()) {
    std::snprintf(buf, sizeof(buf), ", thermal noise kT = %g (seed %" PetscInt_FMT ")",
                  comp.noise.kT, comp.noise.seed);
    d += buf;
  }
  if (scene.membrane)
    d += probe ? ", moving membrane dented by the probe" : ", moving membrane (no probe)";
  PetscReal tmax = 0.0;
  TSGetMaxTime(ts, &tmax);
  std::snprintf(buf, sizeof(buf), ", to t = %g us", (double)tmax);
  return d + buf;
}

static Provenance RunProvenance(const SceneSpec &scene, const ParticleSet &ps, const SpamParams &sp,
                                const FreeEnergyParams &fe, const CompositionParams &comp,
                                const GeometryParams &g, TSType type) {
  Provenance p;
  p.texts = {{"scene", scene.name},
             {"dynamics", comp.dynamics == Dynamics::CahnHilliard ? "ch" : "lg"},
             {"laplacian", LaplacianNames()[(int)sp.laplacian]},
             {"ts_type", type}};
  p.numbers = {{"particles", (double)ps.size()}, {"sigma_um", sp.sigma},
               {"area_um2", g.Area()},           {"a_star", fe.a_star},
               {"lambda_star", fe.lambda_star},  {"kappa", fe.kappa},
               {"mobility", comp.mobility},      {"gamma", comp.gamma}};
  return p;
}

// Mean phi, and the fraction with phi < 0, of the particles within radius [um] of the x axis
// through the centroid (the dented poles of the probed scenes).
static PetscErrorCode PolarComposition(const ParticleSet &ps, Vec phi, double radius, double *mean,
                                       double *negative) {
  const PetscScalar *a;
  Vec3 c;
  double loc[3] = {0, 0, 0}, g[3];
  PetscFunctionBeginUser;
  PetscCall(ps.Centroid(&c));
  PetscCall(VecGetArrayRead(phi, &a));
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    const Vec3 d = ps.pos()[i] - c;
    if (std::hypot(d.y(), d.z()) >= radius) continue;
    loc[0] += 1;
    loc[1] += a[i];
    loc[2] += a[i] < 0;
  }
  PetscCall(VecRestoreArrayRead(phi, &a));
  PetscCallMPI(MPIU_Allreduce(loc, g, 3, MPI_DOUBLE, MPI_SUM, ps.comm()));
  *mean = g[0] > 0 ? g[1] / g[0] : 0.0;
  *negative = g[0] > 0 ? g[2] / g[0] : 0.0;
  PetscFunctionReturn(0);
}

PetscErrorCode RunComposition(MPI_Comm comm, const SceneSpec &scene) {
  GeometryParams g;
  SpamParams sp;
  CurvatureParams curv;
  FreeEnergyParams fe;
  CompositionParams comp;
  InitialParams ip;
  MonitorParams mp;
  OutputParams op;
  CheckpointParams ckp;
  ParticleSet ps;
  SpamSurface surf;
  CompositionProblem problem;
  Mat lap;
  Vec phi;
  TS ts;
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCall(ReadProblemOptions(comm, g, sp, curv, fe, comp, ip));
  PetscCall(mp.SetFromOptions(comm));
  PetscCall(op.SetFromOptions(comm));
  PetscCall(ckp.SetFromOptions(comm));
  FinalStateComparison reference; // -compare_final_state: the reference is checked before the run
  PetscCall(reference.SetFromOptions(comm));
  MembraneParams memp;
  ProbeParams pp;
  CouplingParams cpl;
  if (scene.membrane) {
    PetscCall(memp.SetFromOptions(comm));
    PetscCall(pp.SetFromOptions(comm));
    PetscCall(cpl.SetFromOptions(comm));
    PetscCall(memp.Check(comm));
    if (pp.on) PetscCall(pp.Check(comm, g.EquivalentRadius()));
    PetscCall(cpl.Check(comm));
  }
  PetscCheck(!scene.membrane || ckp.restart.empty(), comm, PETSC_ERR_USER_INPUT,
             "Option -restart: a checkpoint does not hold the membrane's positions and velocities; "
             "scene %s moves the membrane",
             scene.name.c_str());
  const bool curved = fe.coupling != Coupling::None;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const double t0 = MPI_Wtime();
  PetscCall(BuildVesicle(comm, g, sp.sigma, ps, nullptr));
  if (scene.membrane) surf.EnableRefill();
  PetscCall(surf.Setup(ps, sp, g, curved ? &curv : nullptr));
  Probe probe;
  Membrane mem;
  double r0 = 0.0;
  if (scene.membrane) {
    if (pp.on) PetscCall(probe.Setup(ps, pp));
    PetscCall(mem.Setup(ps, memp, sp.sigma, pp.on ? &probe : nullptr));
    PetscCall(mem.MeanRadius(&r0));
  }
  PetscCall(surf.AssembleLaplacian(sp.laplacian, &lap));
  PetscCall(MatViewFromOptions(lap, nullptr,
                               "-spam_lap_view")); // e.g. binary:L.bin, for analysis elsewhere
  PetscCall(problem.Setup(surf, lap, surf.curvature(), fe, comp, g.Area()));
  PetscCall(ps.CreateField("phi", &phi));
  const bool restart = !ckp.restart.empty();
  RunState state;
  if (restart)
    PetscCall(ReadCheckpoint(ps, ckp.restart, phi, &state));
  else
    PetscCall(SetInitialComposition(ps, ip, phi));
  PetscCall(problem.CreateTS(phi, &ts));
  if (restart) PetscCall(ApplyRunState(state, ts, problem));
  CompositionMonitor monitor(problem, mp);
  PetscCall(monitor.Attach(ts, phi, restart ? &state.monitor : nullptr, state.step));
  TSType type;
  PetscCall(TSGetType(ts, &type));
  const Provenance prov = RunProvenance(scene, ps, sp, fe, comp, g, type);
  OutputSeries output(op, prov);
  Vec x, mu;
  PetscCall(ps.CreateVectorField("position", &x));
  PetscCall(ps.PositionsToVec(x));
  PetscCall(ps.CreateField("mu", &mu));
  output.AddField(x, scene.membrane);              // a series of positions when the membrane moves
  output.AddField(surf.density(), scene.membrane); // density and curvature move with the membrane
  if (curved) output.AddField(surf.curvature(), scene.membrane);
  output.AddField(phi, true);
  output.AddField(mu, true);
  // drawn as the particles' triangulation, made again at each output when the membrane moves
  output.SetSurface(
      [&](std::vector<PetscInt> *tri, std::string *why) { return SurfaceTriangles(ps, tri, why); },
      scene.membrane);
  const bool resume = restart && !op.file.empty() && op.file == state.output_file;
  PetscCall(output.Attach(
      ts,
      [&](Vec u) {
        PetscFunctionBeginUser;
        if (scene.membrane) PetscCall(ps.PositionsToVec(x));
        PetscCall(problem.model().ChemicalPotential(u, mu));
        PetscFunctionReturn(0);
      },
      resume ? &state.output : nullptr, state.time));
  if (output.enabled())
    problem.steps().SetLandingTimes([&output](double) { return output.cursor().next; });
  RunState identity;
  identity.particles = ps.size();
  PetscCall(PositionsChecksum(ps, &identity.positions_checksum));
  identity.init_seed = ip.seed;
  identity.geom_seed = g.seed;
  identity.ts_type = type;
  identity.output_file = op.file;
  Checkpointer checkpointer(ckp, prov, problem, monitor, output, identity);
  PetscCall(checkpointer.Attach(ts, state.time));
  const double t1 = MPI_Wtime();
  PetscCall(PetscPrintf(comm, "spamguv %s (%s): scene %s on %d rank(s)\n  %s\n", SPAMGUV_VERSION,
                        Revision(), scene.name.c_str(), size,
                        RunDescription(scene, fe, comp, pp.on, ts).c_str()));
  if (restart)
    PetscCall(PetscPrintf(comm,
                          "  restart from %s at t = %g us, step %" PetscInt_FMT
                          ", dt %g us (saved with -ts_type %s)%s\n",
                          ckp.restart.c_str(), state.time, state.step, state.dt,
                          state.ts_type.c_str(), resume ? "; the output series continues" : ""));
  const char *form[] = {"auto", "implicit", "imex", "explicit"};
  PetscCall(PetscPrintf(comm,
                        "  N = %" PetscInt_FMT
                        ", sigma = %g um, Laplacian %s, -ts_type %s (%s), set-up %.2f s\n",
                        ps.size(), sp.sigma, LaplacianNames()[(int)sp.laplacian].c_str(), type,
                        form[(int)problem.formulation()], t1 - t0));
  if (sp.laplacian == LaplacianType::Seed || sp.laplacian == LaplacianType::Corrected)
    PetscCall(PetscPrintf(comm,
                          "  note: the %s Laplacian is not self-adjoint in the particle weights, "
                          "so the discrete free energy is not "
                          "guaranteed to fall and spurious growing modes may exist "
                          "(docs/theory.md); -spam_laplacian cotangent is "
                          "energy-stable\n",
                          LaplacianNames()[(int)sp.laplacian].c_str()));
  PetscCall(
      TSSetErrorIfStepFails(ts, PETSC_FALSE)); // a failed run is reported below, with a remedy
  CoupledStepper stepper(ps, surf, mem, problem, g, sp, curved ? &curv : nullptr, cpl);
  if (scene.membrane) {
    PetscReal tmax;
    PetscCall(TSGetMaxTime(ts, &tmax));
    PetscCall(stepper.Solve(ts, phi, &lap, tmax, pp.on ? &probe : nullptr));
  } else
    PetscCall(TSSolve(ts, phi));
  const double t2 = MPI_Wtime();
  {
    TSConvergedReason why;
    PetscReal tfail, dtfail;
    PetscInt sfail;
    PetscCall(TSGetConvergedReason(ts, &why));
    if (why < 0) {
      PetscCall(TSGetTime(ts, &tfail));
      PetscCall(TSGetTimeStep(ts, &dtfail));
      PetscCall(TSGetStepNumber(ts, &sfail));
      PetscCall(monitor.Finish());
      const std::string advice =
          monitor.blew_up() ? "Remedy: a smaller -ts_dt or an implicit -ts_type (bdf, beuler)"
                            : problem.steps().StopReason(ts);
      PetscCall(TSDestroy(&ts));
      PetscCall(VecDestroy(&phi));
      PetscCall(MatDestroy(&lap));
      SETERRQ(comm, PETSC_ERR_NOT_CONVERGED,
              "The run stopped at t = %g us after %" PetscInt_FMT
              " steps (last step tried %g us)%s. %s. Outputs and checkpoints written "
              "so far are kept",
              (double)tfail, sfail, (double)dtfail, monitor.blew_up() ? " (blow-up)" : "",
              advice.c_str());
    }
  }
  PetscCall(monitor.Finish());

  PetscReal tf;
  PetscInt steps;
  TSConvergedReason reason;
  PetscCall(TSGetTime(ts, &tf));
  PetscCall(TSGetStepNumber(ts, &steps));
  const MonitorState counts = monitor.state(); // since the start of the run, restarts included
  PetscCall(TSGetConvergedReason(ts, &reason));
  FreeEnergy e;
  double total = 0.0, pmin, pmax;
  PetscCall(problem.model().Energy(phi, &e));
  PetscCall(problem.model().TotalComposition(phi, &total));
  PetscCall(VecRange(phi, &pmin, &pmax));
  PetscCall(PetscPrintf(comm,
                        "  reached t = %g us (%s) in %" PetscInt_FMT " steps, %" PetscInt_FMT
                        " rejected, %" PetscInt_FMT " Newton and %" PetscInt_FMT
                        " Krylov iterations, %.2f s wall\n",
                        tf, TSConvergedReasons[reason], steps, counts.rejections, counts.newton_its,
                        counts.krylov_its, t2 - t1));
  PetscCall(PetscPrintf(
      comm,
      "  free energy %.6g = mixing %.6g + demixing %.6g + coupling %.6g; seed's Eq 46 sum %.6g\n",
      e.total(), e.mixing, e.demixing, e.coupling, e.seed_eq46));
  PetscCall(PetscPrintf(
      comm, "  total composition %.3e (drift %.2e of sum |phi0|), phi in [%.4f, %.4f]\n", total,
      std::abs(total - monitor.initial_total()) / monitor.total_scale(), pmin, pmax));
  {
    double lo, hi;
    problem.model().PhysicalRange(&lo, &hi);
    PetscCall(
        PetscPrintf(comm,
                    "  phi over the accepted steps in [%.4f, %.4f]; physical range [%.4g, %.4g] "
                    "(-comp_range_margin), %" PetscInt_FMT " stages or steps rejected outside it\n",
                    problem.steps().seen_min(), problem.steps().seen_max(), lo, hi,
                    problem.steps().range_rejections()));
  }
  PetscCall(PetscPrintf(comm,
                        "  free-energy increases between accepted steps: %" PetscInt_FMT
                        " (largest relative %.2e)\n",
                        monitor.energy_increases(), monitor.largest_increase()));
  if (comp.dynamics == Dynamics::LandauGinzburg && comp.stat == CompositionStat::Feedback)
    PetscCall(PetscPrintf(comm, "  composition-stat alpha = %.6g\n", problem.model().alpha()));
  if (problem.newton_guards().guess_clips() > 0 || problem.newton_guards().iterate_clips() > 0)
    PetscCall(PetscPrintf(
        comm,
        "  Newton's initial guesses clipped to the last state's phi range at %" PetscInt_FMT
        " particle-solves, iterates to its widened range at %" PetscInt_FMT "\n",
        problem.newton_guards().guess_clips(), problem.newton_guards().iterate_clips()));
  if (problem.newton_guards().bound_failures() > 0)
    PetscCall(PetscPrintf(
        comm,
        "  stages failed by -comp_newton_bound_its (retried with smaller steps): %" PetscInt_FMT
        "\n",
        problem.newton_guards().bound_failures()));

  if (curved) {
    double r = 0.0;
    PetscCall(Correlation(phi, surf.curvature(), &r));
    PetscCall(PetscPrintf(comm, "  correlation of phi with H: %.3f (mean H %.4f 1/um)\n", r,
                          surf.curvature_report().mean_h));
  }
  if (g.shape != Shape::Patch && fe.potential == Potential::Landau) { // the seed's vesicles (Fig 3)
    double pm = 0.0, pn = 0.0;
    PetscCall(PolarComposition(ps, phi, 5.0, &pm, &pn));
    PetscCall(PetscPrintf(comm,
                          "  within 5 um of the x axis (the dented poles): mean phi %.4f, fraction "
                          "with phi < 0 %.3f\n",
                          pm, pn));
  }
  if (scene.membrane) {
    const MembraneCounters &mc = mem.counters();
    const CoupledCounters &cc = stepper.counters();
    double r1, elastic, kinetic;
    PetscCall(mem.MeanRadius(&r1));
    PetscCall(mem.Energies(&elastic, &kinetic));
    PetscCall(PetscPrintf(comm, "  membrane: mean radius %.4f um at start", r0));
    if (pp.on && stepper.radius_after_indent() > 0)
      PetscCall(PetscPrintf(comm, ", %.4f um after the indentation (%g us)",
                            stepper.radius_after_indent(), pp.start + pp.time));
    PetscCall(PetscPrintf(comm,
                          ", %.4f um at the end; elastic energy %.4e, kinetic %.3e m_u um^2/us^2\n",
                          r1, elastic, kinetic));
    PetscCall(PetscPrintf(
        comm,
        "  membrane: %" PetscInt_FMT " substeps, %" PetscInt_FMT
        " force evaluations, %" PetscInt_FMT " neighbour builds; coupling intervals %" PetscInt_FMT
        ": %" PetscInt_FMT " moved, %" PetscInt_FMT " at rest\n",
        mc.substeps, mc.forces, mc.builds, cc.intervals, mc.intervals_moved, mc.intervals_rested));
    if (curved) {
      const CurvatureReport &c = surf.curvature_report();
      PetscCall(PetscPrintf(
          comm, "  curvature at the end: H in [%.4f, %.4f] 1/um, mean %.4f, rms deviation %.4f\n",
          c.min_h, c.max_h, c.mean_h, c.rms_dev_h));
    }
    PetscCall(PetscPrintf(comm,
                          "  operators: %" PetscInt_FMT
                          " refills on the same pattern, %" PetscInt_FMT
                          " made anew, %" PetscInt_FMT " updates skipped (membrane at rest)\n",
                          cc.refills, cc.remade, cc.unchanged));
  }
  PetscCall(VecViewFromOptions(phi, nullptr, "-phi_final_view"));
  PetscCall(reference.Run(ps, phi, e.total(), tf));
  PetscCall(TSDestroy(&ts));
  PetscCall(VecDestroy(&mu));
  PetscCall(VecDestroy(&x));
  PetscCall(VecDestroy(&phi));
  PetscCall(MatDestroy(&lap));
  PetscCall(reference.Verdict(comm)); // after the frees: a mismatch is an input-style error
  PetscFunctionReturn(0);
}

} // namespace spamguv
