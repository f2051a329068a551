#include "spamguv/core/checks.hpp"
#include "spamguv/studies/study.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

namespace spamguv {

// Peak resident memory of this rank [MiB].
static double PeakMemoryMiB() {
  struct rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

// STREAM triad a = b + s c on every rank at once over arrays of n doubles (well beyond the
// caches): the aggregate memory bandwidth [GB/s] of the best of reps passes, counting 24 bytes per
// element as STREAM does.
class StreamTriad {
public:
  StreamTriad(MPI_Comm comm, PetscInt n) : comm_(comm), a_(n, 0.0), b_(n, 1.0), c_(n, 2.0) {}
  PetscErrorCode Measure(PetscInt reps, double *gbs) {
    double best = 1e300;
    const PetscInt n = (PetscInt)a_.size();
    PetscFunctionBeginUser;
    for (PetscInt r = 0; r < reps; ++r) {
      PetscCallMPI(MPI_Barrier(comm_));
      const double t0 = MPI_Wtime();
      const double q = 3.0 + r;
      double *pa = a_.data();
      const double *pb = b_.data(), *pc = c_.data();
      for (PetscInt i = 0; i < n; ++i)
        pa[i] = pb[i] + q * pc[i];
      PetscCallMPI(MPI_Barrier(comm_));
      best = std::min(best, MPI_Wtime() - t0);
    }
    volatile double sink = a_[n / 2]; // keep the loop
    (void)sink;
    PetscMPIInt size;
    PetscCallMPI(MPI_Comm_size(comm_, &size));
    *gbs = 24.0 * n * size / best / 1e9;
    PetscFunctionReturn(0);
  }

private:
  MPI_Comm comm_;
  std::vector<double> a_, b_, c_;
};

// The formats the operator applies are timed in: aij (CSR, as assembled) and sell (sliced ELLPACK,
// as the CH products use by default); the names are PETSc's MatTypes.
static const std::vector<std::string> kApplyFormats = {"aij", "sell"};
constexpr int kApplyRounds = 5;

struct ApplyTiming {
  std::vector<double> seconds, gbs; // per format: best apply [s], bandwidth [GB/s]
  double triad = 0.0;               // the best triad of the same rounds [GB/s]
};

// y = A x on a copy of the assembled matrix in each format. The applies are timed in rounds that
// take turns between the formats and a STREAM triad, so that all of them meet the same state of
// the machine (whose memory bandwidth drifts by tens of percent within minutes); each keeps its
// best over the rounds. Bandwidth counts the minimum traffic of a CSR product, 12 bytes per
// nonzero (value and column index) plus 20 per row (row pointer, x and y once each) [GB/s];
// padding is not counted as traffic.
static PetscErrorCode TimeApplies(Mat a0, const std::vector<std::string> &formats,
                                  PetscInt per_round, StreamTriad &triad, ApplyTiming *out) {
  const std::size_t nf = formats.size();
  std::vector<Mat> a(nf, nullptr);
  std::vector<double> best(nf, 1e300);
  Vec x, y;
  MatInfo info;
  PetscInt m, n;
  MPI_Comm comm = PetscObjectComm((PetscObject)a0);
  PetscFunctionBeginUser;
  for (std::size_t k = 0; k < nf; ++k)
    PetscCall(
        MatConvert(a0, formats[k].c_str(), MAT_INITIAL_MATRIX, &a[k])); // the names are MatTypes
  PetscCall(MatCreateVecs(a0, &x, &y));
  PetscCall(VecSet(x, 1.0));
  for (std::size_t k = 0; k < nf; ++k)
    PetscCall(MatMult(a[k], x, y)); // ghost scatters set up
  out->triad = 0.0;
  for (int round = 0; round < kApplyRounds; ++round) {
    double t = 0.0;
    PetscCall(triad.Measure(2, &t));
    out->triad = std::max(out->triad, t);
    for (std::size_t k = 0; k < nf; ++k)
      for (PetscInt r = 0; r < per_round; ++r) {
        PetscCallMPI(MPI_Barrier(comm));
        const double t0 = MPI_Wtime();
        PetscCall(MatMult(a[k], x, y));
        PetscCallMPI(MPI_Barrier(comm));
        best[k] = std::min(best[k], MPI_Wtime() - t0);
      }
  }
  PetscCall(MatGetInfo(a0, MAT_GLOBAL_SUM, &info));
  PetscCall(MatGetSize(a0, &m, &n));
  out->seconds = best;
  out->gbs.clear();
  for (std::size_t k = 0; k < nf; ++k) {
    out->gbs.push_back((12.0 * info.nz_used + 20.0 * m) / best[k] / 1e9);
    PetscCall(MatDestroy(&a[k]));
  }
  PetscCall(VecDestroy(&x));
  PetscCall(VecDestroy(&y));
  PetscFunctionReturn(0);
}

PetscErrorCode RunSpamBenchmark(MPI_Comm comm) {
  PetscInt nn = 16, reps = 3, products = 50, triad_n = 20000000;
  PetscInt nlist[16] = {10000, 100000, 1000000};
  constexpr PetscInt kMaxTypes = 8;
  char *types[kMaxTypes] = {};
  PetscInt ntypes = kMaxTypes;
  std::vector<std::string> formats;
  PetscMPIInt size;
  GeometryParams g;
  PetscBool set;
  PetscFunctionBeginUser;
  PetscCall(g.SetFromOptions(comm));
  PetscOptionsBegin(comm, nullptr, "SPAM benchmark", "spamguv");
  PetscCall(PetscOptionsIntArray("-bench_n", "Particle counts of the benchmark [-]", nullptr, nlist,
                                 &nn, &set));
  if (!set) nn = 3;
  PetscCall(PetscOptionsInt("-bench_repeat", "Repetitions of each timing (the best is kept) [-]",
                            nullptr, reps, &reps, nullptr));
  PetscCall(PetscOptionsInt(
      "-bench_products",
      "Products y = L x timed per operator and format, against a STREAM triad (0: none) [-]",
      nullptr, products, &products, nullptr));
  PetscCall(PetscOptionsStringArray(
      "-bench_mat_type", "Formats of the timed products: aij (CSR), sell (sliced ELLPACK)", nullptr,
      types, &ntypes, &set));
  if (!set) ntypes = 0;
  PetscCall(PetscOptionsInt("-bench_triad_n", "Doubles per array and rank of the STREAM triad [-]",
                            nullptr, triad_n, &triad_n, nullptr));
  PetscOptionsEnd();
  std::string unknown;
  for (PetscInt k = 0; k < ntypes; ++k) {
    if (std::find(kApplyFormats.begin(), kApplyFormats.end(), std::string(types[k])) !=
        kApplyFormats.end())
      formats.push_back(types[k]);
    else if (unknown.empty())
      unknown = types[k];
    PetscCall(PetscFree(types[k]));
  }
  PetscCheck(unknown.empty(), comm, PETSC_ERR_USER_INPUT,
             "Unknown value '%s' for option -bench_mat_type; known values: aij, sell (a list)",
             unknown.c_str());
  PetscCheck(ntypes < kMaxTypes, comm, PETSC_ERR_USER_INPUT,
             "Option -bench_mat_type takes at most %" PetscInt_FMT " formats", kMaxTypes - 1);
  if (formats.empty()) formats = kApplyFormats;
  const PetscInt per_round = std::max<PetscInt>(1, products / kApplyRounds);
  PetscCall(CheckIntRange(comm, "-bench_repeat", reps, 1, 100));
  PetscCall(CheckIntRange(comm, "-bench_products", products, 0, 100000));
  PetscCall(CheckIntRange(comm, "-bench_triad_n", triad_n, 1000, 1000000000));
  struct Apply {
    PetscInt n;
    LaplacianType op;
    ApplyTiming timing;
  };
  std::vector<Apply> rows;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  StreamTriad triad(comm, products > 0 ? triad_n : 1);
  PetscCall(PetscPrintf(comm,
                        "SPAM core benchmark on %d rank(s): sphere R = %g um, rho* = %g, jittered "
                        "lattice (no anneal)\n",
                        size, g.radius, g.rho_star));
  PetscCall(PetscPrintf(comm, "%10s %8s %8s %12s %14s %10s %10s %10s %10s %9s\n", "N", "sigma",
                        "nbrs", "search [s]", "search [1/s/core]", "seed [s]", "brook [s]",
                        "corr [s]", "rebuild", "mem [MiB]"));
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
    ApplyTiming timing[3];
    for (int t = 0; t < 3; ++t)
      for (PetscInt r = 0; r < reps; ++r) {
        Mat lap;
        PetscCallMPI(MPI_Barrier(comm));
        const double t0 = MPI_Wtime();
        PetscCall(s.AssembleLaplacian((LaplacianType)t, &lap));
        PetscCallMPI(MPI_Barrier(comm));
        t_op[t] = std::min(t_op[t], MPI_Wtime() - t0);
        if (r == 0 && products > 0)
          PetscCall(TimeApplies(lap, formats, per_round, triad, &timing[t]));
        PetscCall(MatDestroy(&lap));
      }
    double mem = PeakMemoryMiB(), mem_max;
    PetscCallMPI(MPIU_Allreduce(&mem, &mem_max, 1, MPI_DOUBLE, MPI_MAX, comm));
    PetscCall(PetscPrintf(comm,
                          "%10" PetscInt_FMT
                          " %8.4f %8.2f %12.4f %14.3e %10.3f %10.3f %10.3f %10" PetscInt_FMT
                          " %9.1f\n",
                          ps.size(), sp.sigma, nbr, best_search, ps.size() / best_search / size,
                          t_op[0], t_op[1], t_op[2], nl.builds(), mem_max));
    for (int t = 0; t < 3 && products > 0; ++t)
      rows.push_back({ps.size(), (LaplacianType)t, timing[t]});
  }
  if (products > 0) {
    PetscCall(
        PetscPrintf(comm,
                    "\nOperator apply y = L x (best of %" PetscInt_FMT
                    " in %d rounds) against the STREAM triad (%" PetscInt_FMT
                    " doubles per rank, best of 2 at the start of each round) on %d rank(s)\n",
                    kApplyRounds * per_round, kApplyRounds, triad_n, size));
    PetscCall(PetscPrintf(comm, "%10s %10s %12s", "N", "operator", "triad GB/s"));
    for (const auto &f : formats)
      PetscCall(PetscPrintf(comm, " %7s [ms] %7s GB/s %8s", f.c_str(), f.c_str(), "of triad"));
    PetscCall(PetscPrintf(comm, "\n"));
    for (const auto &row : rows) {
      const ApplyTiming &a = row.timing;
      PetscCall(PetscPrintf(comm, "%10" PetscInt_FMT " %10s %12.2f", row.n,
                            LaplacianNames()[(int)row.op].c_str(), a.triad));
      for (std::size_t k = 0; k < formats.size(); ++k)
        PetscCall(PetscPrintf(comm, " %12.3f %12.2f %7.0f%%", 1e3 * a.seconds[k], a.gbs[k],
                              100 * a.gbs[k] / a.triad));
      PetscCall(PetscPrintf(comm, "\n"));
    }
    PetscCall(PetscPrintf(comm, "traffic model: 12 bytes per nonzero + 20 per row (CSR values, "
                                "column indices, row pointers, x and y once)\n"));
    PetscCall(PetscPrintf(comm,
                          "mem includes the triad's arrays (3 x %" PetscInt_FMT
                          " doubles; -bench_products 0 leaves them out)\n",
                          triad_n));
  }
  PetscCall(PetscPrintf(comm,
                        "search: cell list + sorted rows within sigma + skin; seed = G, D and D*G; "
                        "corr = degree-%d least squares\n",
                        (int)SpamParams{}.corrected_degree));
  PetscFunctionReturn(0);
}

} // namespace spamguv
