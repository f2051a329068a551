// External probes (seed, "Composition dynamics of GUVs: dynamic membrane"): two rods along +x and
// -x with rounded tips, pushed into the vesicle by a depth over an indentation time. Only their
// force acts on the membrane: a contact penalty k * penetration along the tip surface normal, with
// the net external force removed so that the total momentum stays zero.
#pragma once

#include "spamguv/particles/particles.hpp"

namespace spamguv {

struct ProbeParams {
  bool on = false;          ///< probes present [-]
  double radius = 3.0;      ///< rod radius [um]
  double tip_radius = 1.0;  ///< rounding radius of the tip edge (<= rod radius) [um]
  double depth = 1.5;       ///< indentation depth from first contact [um]
  double time = 12.0;       ///< indentation time [us]
  double start = 0.0;       ///< time the indentation starts [us]
  double stiffness = 100.0; ///< contact stiffness k (force per penetration per particle) [m_u/us^2]

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  /// equivalent_radius: radius of the vesicle [um], which the depth must stay well below.
  PetscErrorCode Check(MPI_Comm comm, double equivalent_radius) const;
};

class Probe {
public:
  /// The tips start touching the particles of largest and smallest x, on the axis through the
  /// centroid. Collective.
  PetscErrorCode Setup(const ParticleSet &ps, const ProbeParams &pp);
  /// Adds the probe accelerations (mass m) to acc on owned particles at time t. Collective.
  PetscErrorCode AddForces(const ParticleSet &ps, double t, std::vector<Vec3> &acc) const;
  /// True when a tip moves somewhere in [t0, t1].
  bool Moving(double t0, double t1) const;
  /// Indentation of each tip from first contact at time t [um].
  double Indentation(double t) const;
  /// Tip positions along x at time t [um].
  double TipPlus(double t) const { return x_plus_ - Indentation(t); }
  double TipMinus(double t) const { return x_minus_ + Indentation(t); }
  const ProbeParams &params() const { return pp_; }
  /// Total force of the +x probe at the last AddForces, before the net force was removed.
  const Vec3 &last_force_plus() const { return f_plus_; }

private:
  ProbeParams pp_;
  double x_plus_ = 0.0, x_minus_ = 0.0, y0_ = 0.0, z0_ = 0.0;
  mutable Vec3 f_plus_ = Vec3::Zero();
};

} // namespace spamguv
