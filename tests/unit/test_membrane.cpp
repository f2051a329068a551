// Elastic membrane: forces against finite differences of the energy, Verlet energy error order,
// momentum with the symmetric probes, longitudinal wave speed and breathing frequency against the
// continuum values from the constitutive law (c^2 = lambda / rho0).
#include "membrane_fixture.hpp"

using namespace spamguv;
using namespace spamguv::test;

namespace {

PetscErrorCode Displace(MembraneFixture &f, double amp, std::uint64_t stream) {
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < f.ps.owned(); ++i) {
    const PetscInt gi = f.ps.begin() + i;
    f.ps.pos()[i] +=
        amp * Vec3(Uniform01(7, stream, 3 * gi) - 0.5, Uniform01(7, stream, 3 * gi + 1) - 0.5,
                   Uniform01(7, stream, 3 * gi + 2) - 0.5);
  }
  f.ps.WrapOwned();
  PetscFunctionReturn(0);
}

PetscErrorCode EnergyAt(MembraneFixture &f, const std::vector<Vec3> &x, double *e) {
  PetscFunctionBeginUser;
  std::copy(x.begin(), x.end(), f.ps.pos().begin());
  PetscCall(f.mem.ComputeForces(0.0));
  PetscCall(f.mem.Energies(e, nullptr));
  PetscFunctionReturn(0);
}

// Directional derivative of E along a random direction v against -sum m a . v.
PetscErrorCode ForceGradientCheck(double *rel) {
  MembraneFixture f;
  f.g = Sphere(800, 2.0);
  f.sigma = SigmaFor(f.g);
  Vec phi;
  PetscFunctionBeginUser;
  PetscCall(f.Build(PETSC_COMM_WORLD));
  PetscCall(f.ps.CreateField("phi", &phi));
  PetscCall(FillField(f.ps, phi,
                      [](const Vec3 &x) { return std::sin(0.3 * x.x()) * std::cos(0.2 * x.z()); }));
  PetscCall(f.mem.SetComposition(phi));
  PetscCall(Displace(f, 0.1 * f.sigma, 1));
  std::vector<Vec3> x(f.ps.pos().begin(), f.ps.pos().begin() + f.ps.owned()), v(x.size()), xp = x,
                                                                                           xm = x;
  for (size_t i = 0; i < x.size(); ++i) {
    const PetscInt gi = f.ps.begin() + (PetscInt)i;
    v[i] = Vec3(Uniform01(9, 1, 3 * gi) - 0.5, Uniform01(9, 1, 3 * gi + 1) - 0.5,
                Uniform01(9, 1, 3 * gi + 2) - 0.5);
  }
  PetscCall(f.mem.ComputeForces(0.0));
  double loc = 0.0, work;
  for (size_t i = 0; i < x.size(); ++i)
    loc += f.ps.mass() * f.mem.accelerations()[i].dot(v[i]);
  PetscCallMPI(MPIU_Allreduce(&loc, &work, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD));
  const double h = 1e-5;
  for (size_t i = 0; i < x.size(); ++i) {
    xp[i] = x[i] + h * v[i];
    xm[i] = x[i] - h * v[i];
  }
  double ep, em;
  PetscCall(EnergyAt(f, xp, &ep));
  PetscCall(EnergyAt(f, xm, &em));
  *rel = std::abs((ep - em) / (2 * h) + work) / std::abs(work);
  PetscCall(VecDestroy(&phi));
  PetscFunctionReturn(0);
}

// Largest |E + K - E0 - K0| over [0, T] with substep dt, undamped.
PetscErrorCode EnergyError(double dt, double tend, double *err) {
  MembraneFixture f;
  f.g = Sphere(600, 2.0);
  f.sigma = SigmaFor(f.g);
  PetscFunctionBeginUser;
  PetscCall(f.Build(PETSC_COMM_WORLD));
  PetscCall(Displace(f, 0.1 * f.sigma, 2));
  PetscCall(f.mem.ComputeForces(0.0));
  double e0, k0, e, k;
  PetscCall(f.mem.Energies(&e0, &k0));
  *err = 0.0;
  const PetscInt n = (PetscInt)std::llround(tend / dt);
  for (PetscInt s = 0; s < n; ++s) {
    PetscCall(f.mem.Substep(s * dt, dt));
    PetscCall(f.mem.Energies(&e, &k));
    *err = std::max(*err, std::abs(e + k - e0 - k0) / e0);
  }
  PetscFunctionReturn(0);
}

} // namespace

TEST(Membrane, ForcesAreTheNegativeEnergyGradient) {
  double rel;
  ASSERT_EQ(ForceGradientCheck(&rel), 0);
  EXPECT_LT(rel, 1e-7);
}

TEST(Membrane, VerletEnergyErrorIsSecondOrder) {
  double e1, e2, e4;
  ASSERT_EQ(EnergyError(0.2, 20.0, &e1), 0);
  ASSERT_EQ(EnergyError(0.1, 20.0, &e2), 0);
  ASSERT_EQ(EnergyError(0.05, 20.0, &e4), 0);
  PetscPrintf(PETSC_COMM_WORLD,
              "  energy error: dt 0.2 %.3e, 0.1 %.3e, 0.05 %.3e; rates %.2f %.2f\n", e1, e2, e4,
              std::log2(e1 / e2), std::log2(e2 / e4));
  EXPECT_GT(std::log2(e1 / e2), 1.8);
  EXPECT_GT(std::log2(e2 / e4), 1.8);
  EXPECT_LT(e4, 1e-2);
}

namespace {

// Longitudinal standing wave u_x = U sin(2 pi x / L) on the flat periodic patch: period against
// L / c with c^2 = lambda0 / rho0 (dP/drho of P = -lambda (rho0/rho - 1) at rho0).
PetscErrorCode WaveSpeedError(double rho_star, Surface surface, double *err) {
  MembraneFixture f;
  f.g.shape = Shape::Patch;
  f.g.patch_side = 24.0;
  f.g.rho_star = rho_star;
  f.g.surface = surface;
  f.g.anneal_steps = surface == Surface::Raw ? 0 : 400;
  f.g.jitter = surface == Surface::Raw ? 0.0 : 1.0;
  PetscFunctionBeginUser;
  PetscCall(f.Build(PETSC_COMM_WORLD));
  const double L = f.g.patch_side, k = 2 * M_PI / L, u0 = 1e-3;
  for (PetscInt i = 0; i < f.ps.owned(); ++i)
    f.ps.pos()[i].x() += u0 * std::sin(k * f.x0[i].x());
  f.ps.WrapOwned();
  PetscCall(f.mem.ComputeForces(0.0));
  const double c = std::sqrt(f.mp.lambda0 / f.SurfaceDensity()), period = L / c;
  double dt;
  PetscCall(f.mem.StableStep(0.25, &dt));
  const PetscInt n = (PetscInt)std::ceil(2.6 * period / dt);
  std::vector<double> t, q;
  for (PetscInt s = 0; s <= n; ++s) {
    double loc[2] = {0, 0}, g[2];
    for (PetscInt i = 0; i < f.ps.owned(); ++i) {
      const double sn = std::sin(k * f.x0[i].x());
      loc[0] += f.ps.Separation(f.x0[i], f.ps.pos()[i]).x() * sn;
      loc[1] += sn * sn;
    }
    PetscCallMPI(MPIU_Allreduce(loc, g, 2, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD));
    t.push_back(s * dt);
    q.push_back(g[0] / g[1]);
    if (s < n) PetscCall(f.mem.Substep(s * dt, dt));
  }
  *err = PeriodFromCrossings(t, q) / period - 1.0;
  PetscFunctionReturn(0);
}

// Uniform breathing of the sphere: a dilation by (1 + d) stretches the area by 2d, the tension
// 2 lambda d pulls inward with 2 T / R per area: rho0 R d'' = -4 lambda d / R, omega = 2 c / R.
PetscErrorCode BreathingError(double rho_star, PetscInt n_particles, double *err) {
  MembraneFixture f;
  f.g = Sphere(n_particles, rho_star);
  f.sigma = SigmaFor(f.g);
  PetscFunctionBeginUser;
  PetscCall(f.Build(PETSC_COMM_WORLD));
  double r0;
  PetscCall(f.mem.MeanRadius(&r0));
  for (PetscInt i = 0; i < f.ps.owned(); ++i)
    f.ps.pos()[i] *= 1.0 + 1e-4;
  PetscCall(f.mem.ComputeForces(0.0));
  const double c = std::sqrt(f.mp.lambda0 / f.SurfaceDensity()), period = M_PI * f.g.radius / c;
  double dt;
  PetscCall(f.mem.StableStep(0.25, &dt));
  const PetscInt n = (PetscInt)std::ceil(2.6 * period / dt);
  std::vector<double> t, x;
  for (PetscInt s = 0; s <= n; ++s) {
    double r;
    PetscCall(f.mem.MeanRadius(&r));
    t.push_back(s * dt);
    x.push_back(r - r0);
    if (s < n) PetscCall(f.mem.Substep(s * dt, dt));
  }
  *err = PeriodFromCrossings(t, x) / period - 1.0;
  PetscFunctionReturn(0);
}

} // namespace

// The substep limit kMembraneStableCfl: bounded energy at it, growth at twice it (measured at
// rho* = 2: stable up to 0.6, unstable from 0.8).
TEST(Membrane, StableLimit) {
  for (double cfl : {kMembraneStableCfl, 2 * kMembraneStableCfl}) {
    MembraneFixture f;
    f.g = Sphere(600, 2.0);
    f.sigma = SigmaFor(f.g);
    ASSERT_EQ(f.Build(PETSC_COMM_WORLD), 0);
    ASSERT_EQ(Displace(f, 0.02 * f.sigma, 2), 0);
    ASSERT_EQ(f.mem.ComputeForces(0.0), 0);
    double dt, e0, k0, e, k;
    ASSERT_EQ(f.mem.StableStep(cfl, &dt), 0);
    f.mem.Energies(&e0, &k0);
    for (int s = 0; s < 2000; ++s)
      ASSERT_EQ(f.mem.Substep(s * dt, dt), 0);
    f.mem.Energies(&e, &k);
    const double ratio = (e + k) / (e0 + k0);
    PetscPrintf(PETSC_COMM_WORLD, "  cfl %.2f: energy ratio after 2000 substeps %.3e\n", cfl,
                ratio);
    if (cfl == kMembraneStableCfl)
      EXPECT_LT(std::abs(ratio - 1), 0.1);
    else
      EXPECT_GT(ratio, 10.0);
  }
}

TEST(Membrane, LongitudinalWaveSpeed) {
  double e2, e8;
  ASSERT_EQ(WaveSpeedError(2.0, Surface::Smooth, &e2), 0);
  ASSERT_EQ(WaveSpeedError(8.0, Surface::Smooth, &e8), 0);
  PetscPrintf(PETSC_COMM_WORLD, "  wave period error: annealed rho* 2 %.4f, 8 %.4f\n", e2, e8);
  EXPECT_LT(std::abs(e8), 0.02);
  EXPECT_LT(std::abs(e2), 0.15);
}

TEST(Membrane, BreathingFrequency) {
  double e2, e8;
  ASSERT_EQ(BreathingError(2.0, 4000, &e2), 0);
  ASSERT_EQ(BreathingError(8.0, 4000, &e8), 0);
  PetscPrintf(PETSC_COMM_WORLD, "  breathing period error: rho* 2 %.4f, 8 %.4f\n", e2, e8);
  EXPECT_LT(std::abs(e8), 0.02);
  EXPECT_LT(std::abs(e2), 0.15);
}

namespace {

PetscErrorCode ProbeMomentum(double *rel, double *dr, double *fx) {
  MembraneFixture f;
  f.ProbedSphere(1000, 1.0, 5.0, 0.0);
  PetscFunctionBeginUser;
  PetscCall(f.Build(PETSC_COMM_WORLD));
  double r0, r1;
  PetscCall(f.mem.MeanRadius(&r0));
  bool moved;
  *fx = 0.0;
  for (int k = 0; k < 8; ++k) {
    PetscCall(f.mem.Advance(k, k + 1.0, &moved));
    *fx = std::min(*fx, f.probe.last_force_plus().x());
  }
  Vec3 p;
  PetscCall(f.mem.Momentum(&p));
  double loc = 0.0, scale;
  for (const Vec3 &v : f.mem.velocities())
    loc += f.ps.mass() * v.norm();
  PetscCallMPI(MPIU_Allreduce(&loc, &scale, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD));
  PetscCall(f.mem.MeanRadius(&r1));
  *rel = p.norm() / scale;
  *dr = r1 - r0;
  PetscFunctionReturn(0);
}

} // namespace

// The two probes push with equal and opposite totals: the momentum stays zero to round-off.
TEST(Membrane, ProbeKeepsMomentumZero) {
  double rel, dr, fx;
  ASSERT_EQ(ProbeMomentum(&rel, &dr, &fx), 0);
  PetscPrintf(PETSC_COMM_WORLD,
              "  |P| / sum m|v| = %.2e, mean radius change %.4f um, largest +x probe force %.3f\n",
              rel, dr, fx);
  EXPECT_LT(rel, 1e-12);
  EXPECT_LT(dr, 0.0);
  EXPECT_LT(fx, 0.0); // the +x probe pushes towards -x
}

namespace {

// Probe in, hold, damp: the membrane comes to rest and stops taking substeps; a change of
// lambda(phi) where the membrane is strained sets it moving again.
PetscErrorCode RestAndWake(PetscInt *rested, bool *still, bool *woke) {
  MembraneFixture f;
  f.ProbedSphere(800, 0.5, 2.0, 2.0);
  f.mp.wake_tol = 1e-6; // the probed membrane is strained by ~1e-3 near the tips
  Vec phi;
  bool moved = true;
  PetscFunctionBeginUser;
  PetscCall(f.Build(PETSC_COMM_WORLD));
  double t = 0.0;
  for (int k = 0; k < 200 && (moved || t < 3.0); ++k, t += 1.0)
    PetscCall(f.mem.Advance(t, t + 1.0, &moved));
  const PetscInt before = f.mem.counters().substeps;
  PetscCall(f.mem.Advance(t, t + 1.0, &moved));
  *still = !moved && f.mem.counters().substeps == before;
  *rested = f.mem.counters().intervals_rested;
  PetscCall(f.ps.CreateField("phi", &phi));
  PetscCall(VecSet(phi, -0.9));
  PetscCall(f.mem.SetComposition(phi));
  PetscCall(f.mem.Advance(t + 1.0, t + 2.0, woke));
  PetscCall(VecDestroy(&phi));
  PetscFunctionReturn(0);
}

} // namespace

TEST(Membrane, RestsUntilTheStressChanges) {
  PetscInt rested;
  bool still, woke;
  ASSERT_EQ(RestAndWake(&rested, &still, &woke), 0);
  EXPECT_GT(rested, 0);
  EXPECT_TRUE(still);
  EXPECT_TRUE(woke);
}
