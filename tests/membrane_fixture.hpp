// Membranes built in code for the membrane tests: a vesicle or a flat periodic patch, the
// membrane in its reference state, and measurements of oscillation periods.
#pragma once

#include "spamguv/geometry/geometry.hpp"
#include "spamguv/physics/membrane.hpp"
#include "spamguv/physics/probe.hpp"
#include "test_util.hpp"

#include <memory>

namespace spamguv::test {

struct MembraneFixture {
  GeometryParams g;
  MembraneParams mp;
  ProbeParams pp;
  double sigma = 1.0;
  ParticleSet ps;
  Probe probe;
  Membrane mem;
  std::vector<Vec3> x0;

  PetscErrorCode Build(MPI_Comm comm) {
    PetscFunctionBeginUser;
    PetscCall(BuildVesicle(comm, g, sigma, ps, nullptr));
    if (pp.on) PetscCall(probe.Setup(ps, pp));
    PetscCall(mem.Setup(ps, mp, sigma, pp.on ? &probe : nullptr));
    x0.assign(ps.pos().begin(), ps.pos().begin() + ps.owned());
    PetscFunctionReturn(0);
  }
  /// A sphere of n particles at rho* = 2 with the probes pushed in by depth [um] over time [us].
  void ProbedSphere(PetscInt n, double depth, double time, double damping) {
    g = Sphere(n, 2.0);
    sigma = SigmaFor(g);
    pp.on = true;
    pp.depth = depth;
    pp.time = time;
    mp.damping = damping;
  }
  /// Rest density N m / A [m_u/um^2].
  double SurfaceDensity() const { return ps.size() * ps.mass() / g.Area(); }
};

/// Period of x(t) from its zero crossings (linear interpolation); needs at least three.
inline double PeriodFromCrossings(const std::vector<double> &t, const std::vector<double> &x) {
  std::vector<double> c;
  for (size_t k = 1; k < x.size(); ++k)
    if ((x[k - 1] < 0) != (x[k] < 0))
      c.push_back(t[k - 1] + (t[k] - t[k - 1]) * x[k - 1] / (x[k - 1] - x[k]));
  if (c.size() < 3) return NAN;
  return 2.0 * (c.back() - c.front()) / (double)(c.size() - 1);
}

} // namespace spamguv::test
