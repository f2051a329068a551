// Coupled stepping of a moving membrane and its composition: Lie (membrane, then composition) or
// Strang (half membrane, composition, half membrane) splitting over coupling intervals. The
// membrane substeps carry phi with the particles (Lagrangian); after it moved, the surface is
// refreshed and the Laplacian refilled (or made anew when the neighbour pattern changed), and the
// composition TS continues on the new operators.
#pragma once

#include "spamguv/physics/membrane.hpp"
#include "spamguv/physics/probe.hpp"
#include "spamguv/timestepping/composition.hpp"

namespace spamguv {

enum class Splitting { Lie, Strang };
enum class Advection { None, Seed };

struct CouplingParams {
  Splitting splitting = Splitting::Lie;
  Advection advection =
      Advection::None;         ///< the seed's extra u . grad phi term (Eqs 41, 42), or none
  double interval = 0.5;       ///< coupling interval while the membrane moves [us]
  double rest_interval = 20.0; ///< coupling interval while it rests [us]
  std::string file;            ///< CSV series of the membrane ("" for none)

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
};

struct CoupledCounters {
  PetscInt refills = 0;   ///< operator refills on the same pattern [-]
  PetscInt remade = 0;    ///< operators made anew on a new pattern [-]
  PetscInt unchanged = 0; ///< coupling intervals without motion: no refill [-]
  PetscInt intervals = 0; ///< coupling intervals [-]
};

class CoupledStepper {
public:
  CoupledStepper(ParticleSet &ps, SpamSurface &surf, Membrane &mem, CompositionProblem &problem,
                 const GeometryParams &g, const SpamParams &sp, const CurvatureParams *curv,
                 const CouplingParams &cpl)
      : ps_(ps), surf_(surf), mem_(mem), problem_(problem), g_(g), sp_(sp), cp_(curv), cpl_(cpl) {}
  ~CoupledStepper();
  /// Advances membrane and composition from the TS time to tend. lap is the run's Laplacian (it
  /// may be replaced by a new matrix; the caller destroys the final one). Collective.
  PetscErrorCode Solve(TS ts, Vec phi, Mat *lap, double tend, const Probe *probe);
  const CoupledCounters &counters() const { return count_; }
  /// Mean radius after the indentation, and the time it was taken [um, us].
  double radius_after_indent() const { return r_indent_; }

private:
  PetscErrorCode MoveMembrane(double t0, double t1, TS ts, Vec phi, Mat *lap);
  PetscErrorCode Advect(Vec phi, const std::vector<Vec3> &x0);
  PetscErrorCode Record(double t, const Probe *probe);

  ParticleSet &ps_;
  SpamSurface &surf_;
  Membrane &mem_;
  CompositionProblem &problem_;
  const GeometryParams &g_;
  const SpamParams &sp_;
  const CurvatureParams *cp_;
  CouplingParams cpl_;
  CoupledCounters count_;
  Mat grad_ = nullptr;
  FILE *fp_ = nullptr;
  double r_indent_ = 0.0;
};

} // namespace spamguv
