#include "spamguv/physics/probe.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/core/common.hpp"

#include <algorithm>
#include <cmath>

namespace spamguv {

PetscErrorCode ProbeParams::SetFromOptions(MPI_Comm comm) {
  PetscBool flg = on ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "External probes along +x and -x", "spamguv");
  PetscCall(OptionsBoolChecked(PetscOptionsObject, "-probe",
                               "Push two symmetric probes into the vesicle along +x and -x", flg,
                               &flg, nullptr));
  PetscCall(PetscOptionsReal("-probe_radius", "Rod radius of a probe [um]", nullptr, radius,
                             &radius, nullptr));
  PetscCall(PetscOptionsReal("-probe_tip_radius",
                             "Rounding radius of the tip edge, at most the rod radius [um]",
                             nullptr, tip_radius, &tip_radius, nullptr));
  PetscCall(PetscOptionsReal("-probe_depth", "Indentation depth from first contact [um]", nullptr,
                             depth, &depth, nullptr));
  PetscCall(PetscOptionsReal("-probe_time", "Indentation time (smooth ramp, then held) [us]",
                             nullptr, time, &time, nullptr));
  PetscCall(PetscOptionsReal("-probe_start", "Time the indentation starts [us]", nullptr, start,
                             &start, nullptr));
  PetscCall(PetscOptionsReal("-probe_stiffness",
                             "Contact stiffness: force per penetration on a particle [m_u/us^2]",
                             nullptr, stiffness, &stiffness, nullptr));
  PetscOptionsEnd();
  on = flg;
  PetscFunctionReturn(0);
}

PetscErrorCode ProbeParams::Check(MPI_Comm comm, double equivalent_radius) const {
  PetscFunctionBeginUser;
  PetscCall(CheckRange(comm, "-probe_radius", radius, 0.0, equivalent_radius, false, true,
                       "um (at most the vesicle radius)"));
  PetscCall(CheckRange(comm, "-probe_tip_radius", tip_radius, 0.0, radius, false, true,
                       "um (at most -probe_radius)"));
  PetscCall(CheckRange(comm, "-probe_depth", depth, 0.0, 0.5 * equivalent_radius, true, true,
                       "um (the two tips must stay apart: at most half the vesicle radius)"));
  PetscCall(CheckPositive(comm, "-probe_time", time, "us"));
  PetscCall(CheckRange(comm, "-probe_start", start, 0.0, INFINITY, true, false, "us"));
  PetscCall(CheckPositive(comm, "-probe_stiffness", stiffness, "m_u/us^2"));
  PetscFunctionReturn(0);
}

PetscErrorCode Probe::Setup(const ParticleSet &ps, const ProbeParams &pp) {
  double loc[2] = {-INFINITY, -INFINITY}, glob[2];
  Vec3 c;
  PetscFunctionBeginUser;
  pp_ = pp;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    loc[0] = std::max(loc[0], ps.pos()[i].x());
    loc[1] = std::max(loc[1], -ps.pos()[i].x());
  }
  PetscCallMPI(MPIU_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_MAX, ps.comm()));
  PetscCall(ps.Centroid(&c));
  x_plus_ = glob[0];
  x_minus_ = -glob[1];
  y0_ = c.y();
  z0_ = c.z();
  PetscFunctionReturn(0);
}

double Probe::Indentation(double t) const {
  const double s = std::clamp((t - pp_.start) / pp_.time, 0.0, 1.0);
  return pp_.depth * s * s * (3.0 - 2.0 * s); // smooth start and stop
}

bool Probe::Moving(double t0, double t1) const {
  return t1 > pp_.start && t0 < pp_.start + pp_.time;
}

// Signed distance from the surface of a rod along +e whose rounded tip face is at the origin
// (rod radius a, edge rounding b), for a point at axial coordinate u and radial distance r;
// (gr, gu) is its gradient in (r, u).
static double RodDistance(double r, double u, double a, double b, double *gr, double *gu) {
  const double dr = r - (a - b), du = b - u;
  if (dr > 0 || du > 0) {
    const double pr = std::max(dr, 0.0), pu = std::max(du, 0.0), d = std::hypot(pr, pu);
    *gr = pr / d;
    *gu = -pu / d;
    return d - b;
  }
  if (-dr < -du) {
    *gr = 1;
    *gu = 0;
    return dr - b;
  }
  *gr = 0;
  *gu = -1;
  return du - b;
}

PetscErrorCode Probe::AddForces(const ParticleSet &ps, double t, std::vector<Vec3> &acc) const {
  const double tips[2] = {TipPlus(t), TipMinus(t)}, dir[2] = {1.0, -1.0};
  std::vector<Vec3> f(ps.owned(), Vec3::Zero());
  double loc[7] = {0, 0, 0, 0, 0, 0, 0}, glob[7];
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    const Vec3 &x = ps.pos()[i];
    for (int k = 0; k < 2; ++k) {
      const double u = dir[k] * (x.x() - tips[k]);
      const Vec3 radial(0.0, x.y() - y0_, x.z() - z0_);
      const double r = radial.norm();
      if (u <= 0 || r >= pp_.radius) continue;
      double gr, gu;
      const double sd = RodDistance(r, u, pp_.radius, pp_.tip_radius, &gr, &gu);
      if (sd >= 0) continue;
      const Vec3 rhat = r > 0 ? Vec3(radial / r) : Vec3::UnitY();
      const Vec3 g = gr * rhat + gu * dir[k] * Vec3::UnitX();
      f[i] += -pp_.stiffness * sd * g;
    }
    for (int d = 0; d < 3; ++d)
      loc[d] += f[i][d];
    if (ps.pos()[i].x() > 0.5 * (tips[0] + tips[1]))
      for (int d = 0; d < 3; ++d)
        loc[4 + d] += f[i][d];
    loc[3] += f[i].norm();
  }
  PetscCallMPI(MPIU_Allreduce(loc, glob, 7, MPI_DOUBLE, MPI_SUM, ps.comm()));
  f_plus_ = Vec3(glob[4], glob[5], glob[6]);
  // remove the net force in proportion to each contact force: equal and opposite totals
  const Vec3 net(glob[0], glob[1], glob[2]);
  const double m = ps.mass();
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    if (glob[3] > 0) f[i] -= net * (f[i].norm() / glob[3]);
    acc[i] += f[i] / m;
  }
  PetscFunctionReturn(0);
}

} // namespace spamguv
