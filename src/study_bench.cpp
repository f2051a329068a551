#include "spamguv/checks.hpp"
#include "spamguv/study.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cstring>
#include <vector>

namespace spamguv {

// Peak resident memory of this rank [MiB].
static double PeakMemoryMiB() {
  struct rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

// STREAM triad a = b + s c on every rank at once over arrays of n doubles (well beyond the
// caches): the aggregate memory bandwidth [GB/s], counting 24 bytes per element as STREAM does.
static PetscErrorCode StreamTriad(MPI_Comm comm, PetscInt n, PetscInt reps, double *gbs) {
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  double best = 1e300;
  PetscFunctionBeginUser;
  for (PetscInt r = 0; r < reps; ++r) {
    PetscCallMPI(MPI_Barrier(comm));
    const double t0 = MPI_Wtime();
    const double q = 3.0 + r;
    double *pa = a.data();
    const double *pb = b.data(), *pc = c.data();
    for (PetscInt i = 0; i < n; ++i) pa[i] = pb[i] + q * pc[i];
    PetscCallMPI(MPI_Barrier(comm));
    best = std::min(best, MPI_Wtime() - t0);
  }
  volatile double sink = a[n / 2]; // keep the loop
  (void)sink;
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  *gbs = 24.0 * n * size / best / 1e9;
  PetscFunctionReturn(0);
}

// y = A x on a copy of the assembled matrix in the given format (AIJ: CSR; SELL: sliced
// ELLPACK), repeated: the best time and the bandwidth it achieves against the minimum traffic of
// a CSR product, 12 bytes per nonzero (value and column index) plus 20 per row (row pointer, x
// and y once each) [GB/s]; SELL's padding is not counted as traffic.
static PetscErrorCode MatMultBandwidth(Mat a0, MatType type, PetscInt reps, double *seconds, double *gbs) {
  Vec x, y;
  Mat a;
  MatInfo info;
  PetscInt m, n;
  double best = 1e300;
  MPI_Comm comm = PetscObjectComm((PetscObject)a0);
  PetscFunctionBeginUser;
  PetscCall(MatConvert(a0, type, MAT_INITIAL_MATRIX, &a)); // a copy in the format timed
  PetscCall(MatCreateVecs(a, &x, &y));
  PetscCall(VecSet(x, 1.0));
  PetscCall(MatMult(a, x, y)); // ghost scatter set up
  for (PetscInt r = 0; r < reps; ++r) {
    PetscCallMPI(MPI_Barrier(comm));
    const double t0 = MPI_Wtime();
    PetscCall(MatMult(a, x, y));
    PetscCallMPI(MPI_Barrier(comm));
    best = std::min(best, MPI_Wtime() - t0);
  }
  PetscCall(MatGetInfo(a, MAT_GLOBAL_SUM, &info));
  PetscCall(MatGetSize(a, &m, &n));
  *seconds = best;
  *gbs = (12.0 * info.nz_used + 20.0 * m) / best / 1e9;
  PetscCall(VecDestroy(&x));
  PetscCall(VecDestroy(&y));
  PetscCall(MatDestroy(&a));
  PetscFunctionReturn(0);
}

PetscErrorCode RunSpamBenchmark(MPI_Comm comm) {
  PetscInt nn = 16, reps = 3, products = 50, triad_n = 20000000;
  PetscInt nlist[16] = {10000, 100000, 1000000};
  char mat_type[64] = "aij";
  PetscMPIInt size;
  GeometryParams g;
  PetscBool set;
  PetscFunctionBeginUser;
  PetscCall(g.SetFromOptions(comm));
  PetscOptionsBegin(comm, nullptr, "SPAM benchmark", "spamguv");
  PetscCall(PetscOptionsIntArray("-bench_n", "Particle counts of the benchmark [-]", nullptr, nlist, &nn, &set));
  if (!set) nn = 3;
  PetscCall(PetscOptionsInt("-bench_repeat", "Repetitions of each timing (the best is kept) [-]", nullptr, reps, &reps, nullptr));
  PetscCall(PetscOptionsInt("-bench_products", "Operator applies y = L x timed per operator, against a STREAM triad (0: none) [-]", nullptr,
                            products, &products, nullptr));
  PetscCall(PetscOptionsString("-bench_mat_type", "Matrix format of the timed operator applies: aij (CSR, as assembled) or sell (sliced ELLPACK, the CH products' default)", nullptr,
                               mat_type, mat_type, sizeof(mat_type), nullptr));
  PetscCall(PetscOptionsInt("-bench_triad_n", "Doubles per array and rank of the STREAM triad [-]", nullptr, triad_n, &triad_n, nullptr));
  PetscOptionsEnd();
  PetscCheck(!std::strcmp(mat_type, "aij") || !std::strcmp(mat_type, "sell"), comm, PETSC_ERR_USER_INPUT,
             "Unknown value '%s' for option -bench_mat_type; known values: aij, sell", mat_type);
  PetscCall(CheckIntRange(comm, "-bench_repeat", reps, 1, 100));
  PetscCall(CheckIntRange(comm, "-bench_products", products, 0, 100000));
  PetscCall(CheckIntRange(comm, "-bench_triad_n", triad_n, 1000, 1000000000));
  struct Apply {
    PetscInt n;
    LaplacianType op;
    double seconds, gbs;
  };
  std::vector<Apply> rows;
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
    double mult_s[3] = {0, 0, 0}, mult_gbs[3] = {0, 0, 0};
    for (int t = 0; t < 3; ++t)
      for (PetscInt r = 0; r < reps; ++r) {
        Mat lap;
        PetscCallMPI(MPI_Barrier(comm));
        const double t0 = MPI_Wtime();
        PetscCall(s.AssembleLaplacian((LaplacianType)t, &lap));
        PetscCallMPI(MPI_Barrier(comm));
        t_op[t] = std::min(t_op[t], MPI_Wtime() - t0);
        if (r == 0 && products > 0) PetscCall(MatMultBandwidth(lap, mat_type, products, &mult_s[t], &mult_gbs[t]));
        PetscCall(MatDestroy(&lap));
      }
    double mem = PeakMemoryMiB(), mem_max;
    PetscCallMPI(MPIU_Allreduce(&mem, &mem_max, 1, MPI_DOUBLE, MPI_MAX, comm));
    PetscCall(PetscPrintf(comm, "%10" PetscInt_FMT " %8.4f %8.2f %12.4f %14.3e %10.3f %10.3f %10.3f %10" PetscInt_FMT " %9.1f\n",
                          ps.size(), sp.sigma, nbr, best_search, ps.size() / best_search / size, t_op[0], t_op[1], t_op[2],
                          nl.builds(), mem_max));
    for (int t = 0; t < 3 && products > 0; ++t) rows.push_back({ps.size(), (LaplacianType)t, mult_s[t], mult_gbs[t]});
  }
  if (products > 0) {
    double triad = 0;
    PetscCall(StreamTriad(comm, triad_n, 10, &triad));
    PetscCall(PetscPrintf(comm, "\nOperator apply y = L x, %s format (best of %" PetscInt_FMT ") against the STREAM triad (%" PetscInt_FMT
                                " doubles per rank, best of 10) in this run: %.2f GB/s on %d rank(s)\n",
                          mat_type, products, triad_n, triad, size));
    PetscCall(PetscPrintf(comm, "%10s %10s %12s %12s %10s\n", "N", "operator", "apply [ms]", "GB/s", "of triad"));
    for (const auto &row : rows)
      PetscCall(PetscPrintf(comm, "%10" PetscInt_FMT " %10s %12.3f %12.2f %9.0f%%\n", row.n, LaplacianNames()[(int)row.op].c_str(), 1e3 * row.seconds,
                            row.gbs, 100 * row.gbs / triad));
    PetscCall(PetscPrintf(comm, "traffic model: 12 bytes per nonzero + 20 per row (CSR values, column indices, row pointers, x and y once)\n"));
  }
  PetscCall(PetscPrintf(comm, "search: cell list + sorted rows within sigma + skin; seed = G, D and D*G; corr = degree-%d least squares\n",
                        (int)SpamParams{}.corrected_degree));
  PetscFunctionReturn(0);
}

} // namespace spamguv
