#include "spamguv/checks.hpp"
#include "spamguv/study.hpp"

#include <sys/resource.h>

namespace spamguv {

// Peak resident memory of this rank [MiB].
static double PeakMemoryMiB() {
  struct rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

PetscErrorCode RunSpamBenchmark(MPI_Comm comm) {
  PetscInt nn = 16, reps = 3;
  PetscInt nlist[16] = {10000, 100000, 1000000};
  PetscMPIInt size;
  GeometryParams g;
  PetscBool set;
  PetscFunctionBeginUser;
  PetscCall(g.SetFromOptions(comm));
  PetscOptionsBegin(comm, nullptr, "SPAM benchmark", "spamguv");
  PetscCall(PetscOptionsIntArray("-bench_n", "Particle counts of the benchmark [-]", nullptr, nlist, &nn, &set));
  if (!set) nn = 3;
  PetscCall(PetscOptionsInt("-bench_repeat", "Repetitions of each timing (the best is kept) [-]", nullptr, reps, &reps, nullptr));
  PetscOptionsEnd();
  PetscCall(CheckIntRange(comm, "-bench_repeat", reps, 1, 100));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  PetscCall(PetscPrintf(comm, "SPAM core benchmark on %d rank(s): sphere R = %g um, rho* = %g, jittered lattice (no anneal)\n",
                        size, g.radius, g.rho_star));
  PetscCall(PetscPrintf(comm, "%10s %8s %8s %12s %14s %10s %10s %10s %10s %9s\n", "N", "sigma", "nbrs", "search [s]",
                        "search [1/s/core]", "seed [s]", "brook [s]", "corr [s]", "rebuild", "mem [MiB]"));
  for (PetscInt q = 0; q < nn; ++q) {
    GeometryParams gq = g;
    gq.n_particles = nlist[q];
    gq.anneal_steps = 0;
    SpamParams sp;
    sp.sigma = std::sqrt(g.rho_star * g.Area() / nlist[q]);
    ParticleSet ps;
    PetscCall(BuildVesicle(comm, gq, sp.sigma, ps, nullptr));
    // neighbour search alone: ghost layer fixed, cell list and sorted rows rebuilt
    NeighbourList nl;
    PetscCall(nl.Build(ps, sp.sigma, sp.skin * sp.sigma));
    double best_search = 1e300;
    for (PetscInt r = 0; r < reps; ++r) {
      PetscCallMPI(MPI_Barrier(comm));
      const double t0 = MPI_Wtime();
      PetscCall(nl.Build(ps, sp.sigma, sp.skin * sp.sigma));
      PetscCallMPI(MPI_Barrier(comm));
      best_search = std::min(best_search, MPI_Wtime() - t0);
    }
    double t_op[3] = {1e300, 1e300, 1e300};
    sp.laplacian = LaplacianType::Corrected;
    SpamSurface s;
    PetscCall(s.Setup(ps, sp, gq, nullptr));
    double nbr;
    PetscInt nmin, nmax;
    PetscCall(s.NeighbourStats(&nbr, &nmin, &nmax));
    for (int t = 0; t < 3; ++t)
      for (PetscInt r = 0; r < reps; ++r) {
        Mat lap;
        PetscCallMPI(MPI_Barrier(comm));
        const double t0 = MPI_Wtime();
        PetscCall(s.AssembleLaplacian((LaplacianType)t, &lap));
        PetscCallMPI(MPI_Barrier(comm));
        t_op[t] = std::min(t_op[t], MPI_Wtime() - t0);
        PetscCall(MatDestroy(&lap));
      }
    double mem = PeakMemoryMiB(), mem_max;
    PetscCallMPI(MPIU_Allreduce(&mem, &mem_max, 1, MPI_DOUBLE, MPI_MAX, comm));
    PetscCall(PetscPrintf(comm, "%10" PetscInt_FMT " %8.4f %8.2f %12.4f %14.3e %10.3f %10.3f %10.3f %10" PetscInt_FMT " %9.1f\n",
                          ps.size(), sp.sigma, nbr, best_search, ps.size() / best_search / size, t_op[0], t_op[1], t_op[2],
                          nl.builds(), mem_max));
  }
  PetscCall(PetscPrintf(comm, "search: cell list + sorted rows within sigma + skin; seed = G, D and D*G; corr = degree-%d least squares\n",
                        (int)SpamParams{}.corrected_degree));
  PetscFunctionReturn(0);
}

} // namespace spamguv
