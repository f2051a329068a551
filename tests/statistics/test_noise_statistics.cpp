// Thermal noise against the equilibrium statistics of the linearised dynamics (docs/theory.md,
// "Thermal fluctuations"). About a uniform state in a well of the quartic, with no coupling, each
// W-orthonormal eigenmode v_k of K v = lambda W v (K = -W L, the cotangent Laplacian of a sphere)
// has the amplitude a_k = v_k^T W (phi - phi0) with
//   <a_k^2> = kT / (V'' + kappa lambda_k) and lag-one correlation (1 - x_k) / (1 + x_k)
// under the implicit midpoint rule, x_k = r_k dt / 2 with the mode's rate r_k (CH: M* lambda_k
// (V'' + kappa lambda_k), LG: Gamma* (V'' + kappa lambda_k)), at any step. Backward Euler gives
// the variance times 2 / (2 + r_k dt) and the correlation 1 / (1 + r_k dt); the trapezoidal
// rule equals the midpoint rule here. The modes are taken in groups of 2l + 1 (the shells
// l = 1..10 on the sphere); on the periodic square they are the discrete Fourier modes. Every
// bound is four standard errors of the measured mean (batch means over the run); CH keeps a_0.
// The seed is 7 (SPAMGUV_TEST_SEED draws another realisation; SPAMGUV_NOISE_SPECTRUM=PREFIX
// writes the per-mode spectra that tools/plot_noise_spectrum.py draws).
#include "composition_fixture.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace spamguv;

namespace {

constexpr double kT = 1e-3;
constexpr int kBurn = 100, kBatches = 20, kShells = 10;

// The eigenmodes of the run's operator and the amplitudes recorded at each step, on every rank.
struct ModeRecorder {
  Eigen::MatrixXd u;      // W^(1/2) v_k as columns: a = u^T (W^(1/2) (phi - phi0))
  Eigen::VectorXd lambda; // eigenvalues of -L, ascending
  Eigen::VectorXd sqrt_w, phi0;
  VecScatter scatter = nullptr;
  Vec all = nullptr;
  std::vector<Eigen::VectorXd> a; // per step after the burn-in
  ~ModeRecorder() {
    VecScatterDestroy(&scatter);
    VecDestroy(&all);
  }

  PetscErrorCode Build(Mat lap, Vec areas, Vec phi0v, int modes) {
    PetscInt n;
    IS is;
    Mat *sub;
    Vec wall;
    VecScatter ws;
    PetscFunctionBeginUser;
    PetscCall(MatGetSize(lap, &n, nullptr));
    PetscCall(ISCreateStride(PETSC_COMM_SELF, n, 0, 1, &is));
    PetscCall(MatCreateSubMatrices(lap, 1, &is, &is, MAT_INITIAL_MATRIX, &sub));
    PetscCall(ISDestroy(&is));
    PetscCall(VecScatterCreateToAll(areas, &ws, &wall));
    PetscCall(VecScatterBegin(ws, areas, wall, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterEnd(ws, areas, wall, INSERT_VALUES, SCATTER_FORWARD));
    const PetscScalar *w;
    PetscCall(VecGetArrayRead(wall, &w));
    sqrt_w.resize(n);
    for (PetscInt i = 0; i < n; ++i)
      sqrt_w[i] = std::sqrt(PetscRealPart(w[i]));
    // S = W^(1/2) (-L) W^(-1/2) = W^(-1/2) K W^(-1/2), symmetrised
    Eigen::MatrixXd s = Eigen::MatrixXd::Zero(n, n);
    for (PetscInt i = 0; i < n; ++i) {
      PetscInt nc;
      const PetscInt *cols;
      const PetscScalar *vals;
      PetscCall(MatGetRow(sub[0], i, &nc, &cols, &vals));
      for (PetscInt c = 0; c < nc; ++c)
        s(i, cols[c]) = -PetscRealPart(vals[c]) * sqrt_w[i] / sqrt_w[cols[c]];
      PetscCall(MatRestoreRow(sub[0], i, &nc, &cols, &vals));
    }
    PetscCall(VecRestoreArrayRead(wall, &w));
    PetscCall(VecDestroy(&wall));
    PetscCall(VecScatterDestroy(&ws));
    PetscCall(MatDestroySubMatrices(1, &sub));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (s + s.transpose()));
    u = eig.eigenvectors().leftCols(modes);
    lambda = eig.eigenvalues().head(modes);
    PetscCall(VecScatterCreateToAll(phi0v, &scatter, &all));
    PetscCall(Gather(phi0v, &phi0));
    PetscFunctionReturn(0);
  }
  PetscErrorCode Gather(Vec v, Eigen::VectorXd *out) {
    const PetscScalar *p;
    PetscInt n;
    PetscFunctionBeginUser;
    PetscCall(VecScatterBegin(scatter, v, all, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterEnd(scatter, v, all, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGetSize(all, &n));
    PetscCall(VecGetArrayRead(all, &p));
    out->resize(n);
    for (PetscInt i = 0; i < n; ++i)
      (*out)[i] = PetscRealPart(p[i]);
    PetscCall(VecRestoreArrayRead(all, &p));
    PetscFunctionReturn(0);
  }
  static PetscErrorCode Record(TS, PetscInt step, PetscReal, Vec phi, void *ctx) {
    auto *m = static_cast<ModeRecorder *>(ctx);
    Eigen::VectorXd x;
    PetscFunctionBeginUser;
    PetscCall(m->Gather(phi, &x));
    if (step > kBurn) m->a.push_back(m->u.transpose() * m->sqrt_w.cwiseProduct(x - m->phi0));
    PetscFunctionReturn(0);
  }
};

// Mean and standard error (batch means) of a per-step quantity.
struct Estimate {
  double mean = 0, se = 0;
};
Estimate BatchMean(const std::vector<double> &num, const std::vector<double> &den) {
  const size_t b = num.size() / kBatches;
  double tn = 0, td = 0;
  std::vector<double> r(kBatches);
  for (int k = 0; k < kBatches; ++k) {
    double n = 0, d = 0;
    for (size_t i = k * b; i < (k + 1) * b; ++i) {
      n += num[i];
      d += den[i];
    }
    r[k] = n / d;
    tn += n;
    td += d;
  }
  Estimate e;
  e.mean = tn / td;
  double v = 0;
  for (double x : r)
    v += (x - e.mean) * (x - e.mean);
  e.se = std::sqrt(v / (kBatches - 1) / kBatches);
  return e;
}

struct Case {
  Dynamics dynamics;
  const char *ts_type, *dt;
  PetscInt steps;
  bool patch = false; // the periodic square lattice 24 x 24 (its modes are Fourier modes)
};

void CheckModeStatistics(const Case &c) {
  test::CompositionRun r;
  r.g = test::Sphere(642, 2.0, Surface::Raw);
  r.g.radius = 5.0;
  if (c.patch) {
    r.g.shape = Shape::Patch;
    r.g.patch_side = 24.0;
    r.g.n_particles = 576;
    r.g.jitter = 0.0;
  }
  r.sp.sigma = test::SigmaFor(r.g);
  r.sp.laplacian = LaplacianType::Cotangent;
  r.fe.potential = Potential::Quartic; // rho_s (phi^2 - 1)^2, V''(-1) = 8
  r.fe.coupling = Coupling::None;
  r.comp.dynamics = c.dynamics;
  r.comp.mobility = 1.0;
  r.comp.gamma = 1.0;
  r.comp.noise.kT = kT;
  r.comp.noise.seed =
      std::getenv("SPAMGUV_TEST_SEED") ? std::atoi(std::getenv("SPAMGUV_TEST_SEED")) : 7;
  ASSERT_EQ(r.Build(PETSC_COMM_WORLD), 0);
  ASSERT_EQ(VecSet(r.phi, -1.0), 0);
  const int modes = (kShells + 1) * (kShells + 1);
  ModeRecorder rec;
  ASSERT_EQ(rec.Build(r.lap, r.s.lumped_areas(), r.phi, modes), 0);
  const std::string steps = std::to_string(c.steps);
  const std::vector<std::pair<const char *, const char *>> opts = {
      {"-ts_type", c.ts_type}, {"-ts_adapt_type", "none"},       {"-ts_dt", c.dt},
      {"-ts_max_time", "1e9"}, {"-ts_max_steps", steps.c_str()}, {"-ts_rtol", "1e-7"},
      {"-ts_atol", "1e-7"}};
  for (const auto &o : opts)
    PetscOptionsSetValue(nullptr, o.first, o.second);
  TS ts;
  double total0, total;
  ASSERT_EQ(r.problem.model().TotalComposition(r.phi, &total0), 0);
  ASSERT_EQ(r.problem.CreateTS(r.phi, &ts), 0);
  ASSERT_EQ(TSMonitorSet(ts, ModeRecorder::Record, &rec, nullptr), 0);
  ASSERT_EQ(TSSolve(ts, r.phi), 0);
  TSDestroy(&ts);
  for (const auto &o : opts)
    PetscOptionsClearValue(nullptr, o.first);
  ASSERT_EQ(r.problem.model().TotalComposition(r.phi, &total), 0);
  ASSERT_EQ(rec.a.size(), (size_t)(c.steps - kBurn));

  const double d2v = r.fe.d2V(-1.0), dt = std::atof(c.dt);
  // the trapezoidal rule (cn) equals the midpoint rule on a linear problem
  const bool midpoint = std::string(c.ts_type) == "theta" || std::string(c.ts_type) == "cn",
             ch = c.dynamics == Dynamics::CahnHilliard;
  if (const char *path = std::getenv("SPAMGUV_NOISE_SPECTRUM")) { // per mode, for the figure
    PetscMPIInt rank;
    MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
    FILE *f = rank == 0 ? std::fopen((std::string(path) + "_" + c.ts_type + (ch ? "_ch" : "_lg") +
                                      (c.patch ? "_patch" : "") + ".txt")
                                         .c_str(),
                                     "w")
                        : nullptr;
    if (f)
      std::fprintf(f, "# mode lambda_k [1/um^2] measured <a_k^2> theory kT/(V''+kappa lambda_k)\n");
    for (int k = 0; f && k < modes; ++k) {
      double sum = 0;
      for (const auto &a : rec.a)
        sum += a[k] * a[k];
      std::fprintf(f, "%d %.10g %.10g %.10g\n", k, rec.lambda[k], sum / rec.a.size(),
                   kT / (d2v + r.fe.kappa * rec.lambda[k]));
    }
    if (f) std::fclose(f);
  }
  if (ch) { // a_0 is kept
    EXPECT_LE(std::abs(total - total0), 1e-12 * std::abs(total0));
  }
  // each mode's stationary variance and lag-one correlation under the scheme
  std::vector<double> var(modes), rho(modes);
  for (int k = 0; k < modes; ++k) {
    const double stiff = d2v + r.fe.kappa * rec.lambda[k];
    const double x = (ch ? r.comp.mobility * rec.lambda[k] * stiff : r.comp.gamma * stiff) * dt;
    var[k] = kT / stiff * (midpoint ? 1.0 : 2.0 / (2.0 + x));
    rho[k] = midpoint ? (1 - x / 2) / (1 + x / 2) : 1 / (1 + x);
  }
  for (int l = 1; l <= kShells; ++l) {
    // per step: sum over the shell of a_k^2 / <a_k^2> and a_k(n) a_k(n+1) against its theory
    std::vector<double> var_num, var_den, cor_num, cor_den;
    double cor_theory_num = 0, cor_theory_den = 0;
    for (int k = l * l; k < (l + 1) * (l + 1); ++k) {
      cor_theory_num += var[k] * rho[k];
      cor_theory_den += var[k];
    }
    for (size_t n = 0; n + 1 < rec.a.size(); ++n) {
      double vn = 0, vd = 0, cn = 0, cd = 0;
      for (int k = l * l; k < (l + 1) * (l + 1); ++k) {
        vn += rec.a[n][k] * rec.a[n][k] / var[k];
        vd += 1.0;
        cn += rec.a[n][k] * rec.a[n + 1][k];
        cd += rec.a[n][k] * rec.a[n][k];
      }
      var_num.push_back(vn);
      var_den.push_back(vd);
      cor_num.push_back(cn);
      cor_den.push_back(cd);
    }
    const Estimate v = BatchMean(var_num, var_den), q = BatchMean(cor_num, cor_den);
    const double q_theory = cor_theory_num / cor_theory_den;
    PetscPrintf(PETSC_COMM_WORLD,
                "  modes %3d-%3d: variance ratio %.4f +- %.4f, lag-one correlation %.4f +- %.4f "
                "(theory %.4f)\n",
                l * l, (l + 1) * (l + 1) - 1, v.mean, v.se, q.mean, q.se, q_theory);
    EXPECT_LT(v.se, 0.1) << "shell " << l;
    EXPECT_LE(std::abs(v.mean - 1.0), 4 * v.se) << "variance ratio, shell " << l << ": " << v.mean;
    EXPECT_LE(std::abs(q.mean - q_theory), 4 * q.se)
        << "lag-one correlation, shell " << l << ": " << q.mean << " against " << q_theory;
  }
}

} // namespace

TEST(ThermalNoise, CahnHilliardMidpointModeSpectrumAndCorrelation) {
  CheckModeStatistics(
      {Dynamics::CahnHilliard, "theta", "0.3", 10000}); // and 1e4 steps keep sum W phi
}

TEST(ThermalNoise, CahnHilliardTrapezoidalModeSpectrumAndCorrelation) {
  CheckModeStatistics({Dynamics::CahnHilliard, "cn", "0.3", 4000});
}

TEST(ThermalNoise, CahnHilliardBackwardEulerModeSpectrumAndCorrelation) {
  CheckModeStatistics({Dynamics::CahnHilliard, "beuler", "0.3", 4000});
}

TEST(ThermalNoise, CahnHilliardFourierModesOnThePatch) {
  CheckModeStatistics({Dynamics::CahnHilliard, "cn", "0.3", 4000, true});
}

TEST(ThermalNoise, LandauGinzburgMidpointModeSpectrumAndCorrelation) {
  CheckModeStatistics({Dynamics::LandauGinzburg, "theta", "0.05", 4000});
}

// The increments depend on (seed, step, edge) only: a repeated run is bitwise the same, another
// seed is not, and an increment keeps sum_i W_i eta_i = 0.
TEST(ThermalNoise, RepeatedRunIsBitwiseEqual) {
  auto run = [](PetscInt seed, Vec *out) {
    test::CompositionRun r;
    r.g = test::Sphere(642, 2.0, Surface::Raw);
    r.g.radius = 5.0;
    r.sp.sigma = test::SigmaFor(r.g);
    r.sp.laplacian = LaplacianType::Cotangent;
    r.fe.potential = Potential::Quartic;
    r.fe.coupling = Coupling::None;
    r.comp.noise.kT = kT;
    r.comp.noise.seed = seed;
    PetscFunctionBeginUser;
    PetscCall(r.Build(PETSC_COMM_WORLD));
    PetscCall(VecSet(r.phi, -1.0));
    const std::vector<std::pair<const char *, const char *>> opts = {
        {"-ts_type", "cn"}, {"-ts_adapt_type", "none"}, {"-ts_dt", "0.3"}, {"-ts_max_time", "15"}};
    for (const auto &o : opts)
      PetscCall(PetscOptionsSetValue(nullptr, o.first, o.second));
    TS ts;
    PetscCall(r.problem.CreateTS(r.phi, &ts));
    PetscCall(TSSolve(ts, r.phi));
    PetscCall(TSDestroy(&ts));
    for (const auto &o : opts)
      PetscCall(PetscOptionsClearValue(nullptr, o.first));
    PetscCall(VecDuplicate(r.phi, out));
    PetscCall(VecCopy(r.phi, *out));
    PetscFunctionReturn(0);
  };
  Vec a, b, c;
  ASSERT_EQ(run(3, &a), 0);
  ASSERT_EQ(run(3, &b), 0);
  ASSERT_EQ(run(4, &c), 0);
  PetscBool same, other;
  ASSERT_EQ(VecEqual(a, b, &same), 0);
  ASSERT_EQ(VecEqual(a, c, &other), 0);
  EXPECT_TRUE(same);
  EXPECT_FALSE(other);
  PetscReal lo, hi;
  ASSERT_EQ(VecRange(a, &lo, &hi), 0);
  EXPECT_GT(hi - lo, 1e-3); // the run moved
  VecDestroy(&a);
  VecDestroy(&b);
  VecDestroy(&c);
}

TEST(ThermalNoise, ConservedIncrementHasZeroWeightedSum) {
  test::CompositionRun r;
  r.g = test::Sphere(642, 2.0, Surface::Raw);
  r.sp.sigma = test::SigmaFor(r.g);
  r.sp.laplacian = LaplacianType::Cotangent;
  ASSERT_EQ(r.Build(PETSC_COMM_WORLD), 0);
  ThermalNoise noise;
  ASSERT_EQ(noise.SetupConserved(r.lap, r.s.lumped_areas(), 1.0, 1.0, 11), 0);
  Vec eta;
  ASSERT_EQ(VecDuplicate(r.phi, &eta), 0);
  for (PetscInt step : {0, 1, 1000}) {
    ASSERT_EQ(noise.Increment(step, 1.0, eta), 0);
    PetscScalar sum;
    PetscReal n1;
    Vec weighted;
    ASSERT_EQ(VecDuplicate(eta, &weighted), 0);
    ASSERT_EQ(VecPointwiseMult(weighted, eta, r.s.lumped_areas()), 0);
    ASSERT_EQ(VecSum(weighted, &sum), 0);
    ASSERT_EQ(VecNorm(weighted, NORM_1, &n1), 0);
    EXPECT_GT(n1, 1.0); // not zero
    EXPECT_LE(std::abs(PetscRealPart(sum)), 1e-13 * n1) << "step " << step;
    VecDestroy(&weighted);
  }
  VecDestroy(&eta);
}
