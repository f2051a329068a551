#include "spamguv/geometry/geometry.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/geometry/geometry_cache.hpp"
#include "spamguv/particles/kernel.hpp"
#include "spamguv/particles/neighbours.hpp"

#include <cmath>

namespace spamguv {

static const std::vector<std::string> kShapeNames = {"sphere", "ellipsoid", "patch"};
static const std::vector<std::string> kSurfaceNames = {"smooth", "rough", "raw"};
static const std::vector<std::string> kOrderNames = {"lattice", "bands"};

const std::vector<std::string> &ShapeNames() {
  return kShapeNames;
}
const std::vector<std::string> &SurfaceNames() {
  return kSurfaceNames;
}
const std::vector<std::string> &OrderNames() {
  return kOrderNames;
}

PetscErrorCode GeometryParams::SetFromOptions(MPI_Comm comm) {
  PetscBool set;
  int shape_i = (int)shape, surface_i = (int)surface, order_i = (int)order;
  PetscInt naxes = 3;
  PetscReal ax[3] = {axes[0], axes[1], axes[2]};
  std::string cache_source;
  char cache_dir[PETSC_MAX_PATH_LEN];
  PetscBool cache_set;
  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(cache_dir, DefaultVesicleCache(&cache_source).c_str(), sizeof(cache_dir)));
  PetscOptionsBegin(comm, nullptr, "Vesicle geometry", "spamguv");
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-geom_shape",
                              "Membrane shape: sphere, ellipsoid or patch (flat, periodic)",
                              kShapeNames, &shape_i, &set));
  PetscCall(
      OptionsEnumByName(PetscOptionsObject, "-geom_surface",
                        "Annealing preset: smooth, rough (loose, seeded dents) or raw (no anneal)",
                        kSurfaceNames, &surface_i, &set));
  surface = (Surface)surface_i;
  switch (surface) { // presets first, so that the options below override them
  case Surface::Smooth:
    anneal_steps = 3000;
    constraint_tol = 1e-9;
    bumps = 0;
    break;
  case Surface::Rough:
    anneal_steps = 300;
    constraint_tol = 0.05;
    bumps = 60;
    break;
  case Surface::Raw:
    anneal_steps = 0;
    constraint_tol = 1e-9;
    bumps = 0;
    break;
  default:
    SETERRQ(comm, PETSC_ERR_SUP, "Unknown surface preset");
  }
  PetscCall(OptionsEnumByName(
      PetscOptionsObject, "-geom_order",
      "Particle order: lattice (Fibonacci index) or bands (latitude bands by azimuth)", kOrderNames,
      &order_i, &set));
  order = (ParticleOrder)order_i;
  // a shape's, an order's or a preset's own options are read only where they apply (all under
  // -help), so that a run names the ones it ignored (WarnUnusedOptions)
  const bool help = PetscOptionsObject->printhelp;
  if (help || order == ParticleOrder::Bands)
    PetscCall(
        PetscOptionsReal("-geom_band_rows",
                         "Height of a band of -geom_order bands [rows of particles at the equator]",
                         nullptr, band_rows, &band_rows, nullptr));
  PetscCall(
      PetscOptionsReal("-geom_radius", "Sphere radius R [um]", nullptr, radius, &radius, nullptr));
  if (help || (Shape)shape_i == Shape::Ellipsoid)
    PetscCall(PetscOptionsRealArray("-geom_axes", "Ellipsoid semi-axes a,b,c [um]", nullptr, ax,
                                    &naxes, &set));
  PetscCheck(!set || naxes == 3, comm, PETSC_ERR_USER_INPUT,
             "Option -geom_axes needs exactly 3 values (a,b,c in um), got %" PetscInt_FMT, naxes);
  if (help || (Shape)shape_i == Shape::Patch)
    PetscCall(PetscOptionsReal("-geom_patch_side", "Flat patch side length L [um]", nullptr,
                               patch_side, &patch_side, nullptr));
  PetscCall(PetscOptionsReal("-geom_rho_star", "Reduced density rho* = N sigma^2 / A (Eq 44) [-]",
                             nullptr, rho_star, &rho_star, nullptr));
  PetscCall(PetscOptionsInt("-geom_n", "Particle count N (0: from -geom_rho_star) [-]", nullptr,
                            n_particles, &n_particles, nullptr));
  PetscCall(PetscOptionsInt("-geom_seed", "Seed of the random initial placement [-]", nullptr, seed,
                            &seed, nullptr));
  PetscCall(PetscOptionsReal("-geom_jitter",
                             "Random displacement of the initial lattice [lattice spacings]",
                             nullptr, jitter, &jitter, nullptr));
  PetscCall(PetscOptionsInt("-geom_anneal_steps", "Annealing steps [-]", nullptr, anneal_steps,
                            &anneal_steps, nullptr));
  if (help || anneal_steps > 0) {
    PetscCall(PetscOptionsReal(
        "-geom_anneal_a", "Annealing pressure constant a, P = a rho^2 (Eq 43) [um^4/(m_u us^2)]",
        nullptr, anneal_a, &anneal_a, nullptr));
    PetscCall(PetscOptionsReal("-geom_anneal_cfl",
                               "Annealing step as a fraction of sigma^2/sqrt(a m) [-]", nullptr,
                               anneal_cfl, &anneal_cfl, nullptr));
    PetscCall(PetscOptionsReal("-geom_anneal_damping", "Annealing velocity damping rate [1/us]",
                               nullptr, anneal_damping, &anneal_damping, nullptr));
  }
  PetscCall(PetscOptionsReal(
      "-geom_constraint_tol",
      "Distance a particle may leave the ideal surface before it is projected back [um]", nullptr,
      constraint_tol, &constraint_tol, nullptr));
  PetscCall(PetscOptionsInt("-geom_bumps",
                            "Number of seeded Gaussian dents and bulges added after the anneal [-]",
                            nullptr, bumps, &bumps, nullptr));
  if (help || bumps > 0) {
    PetscCall(PetscOptionsReal("-geom_bump_amplitude", "Largest height of a dent or bulge [um]",
                               nullptr, bump_amplitude, &bump_amplitude, nullptr));
    PetscCall(PetscOptionsReal("-geom_bump_width",
                               "Width (standard deviation) of a dent or bulge [um]", nullptr,
                               bump_width, &bump_width, nullptr));
  }
  PetscCall(PetscOptionsString("-geom_cache",
                               "Vesicle cache directory or none (default $SPAMGUV_CACHE, "
                               "$XDG_CACHE_HOME/spamguv, ~/.cache/spamguv)",
                               nullptr, cache_dir, cache_dir, sizeof(cache_dir), &cache_set));
  PetscOptionsEnd();
  const std::string cache_option =
      cache_set ? "-geom_cache" : "-geom_cache (default from " + cache_source + ")";
  PetscCall(ResolveVesicleCache(comm, cache_dir, cache_option, &cache));
  shape = (Shape)shape_i;
  axes = Vec3(ax[0], ax[1], ax[2]);
  PetscFunctionReturn(0);
}

PetscErrorCode GeometryParams::Check(MPI_Comm comm, double sigma) const {
  PetscFunctionBeginUser;
  PetscCall(CheckPositive(comm, "-spam_sigma", sigma, "um"));
  PetscCall(CheckPositive(comm, "-geom_radius", radius, "um"));
  if (shape == Shape::Ellipsoid)
    for (int d = 0; d < 3; ++d)
      PetscCall(CheckPositive(comm, "-geom_axes", axes[d], "um"));
  if (shape == Shape::Patch) // the patch's own option: a sphere or an ellipsoid does not read it
    PetscCall(CheckRange(comm, "-geom_patch_side", patch_side, 8.0 * sigma, INFINITY, true, false,
                         "um (at least 8 sigma, so that no kernel sees a periodic image twice)"));
  PetscCall(CheckPositive(comm, "-geom_rho_star", rho_star, "(dimensionless)"));
  PetscCheck(n_particles == 0 || n_particles >= 10, comm, PETSC_ERR_USER_INPUT,
             "Option -geom_n = %" PetscInt_FMT
             " is out of range: allowed 0 (from -geom_rho_star) or >= 10",
             n_particles);
  const PetscInt n = ParticleCount(sigma);
  PetscCheck(n >= 10, comm, PETSC_ERR_USER_INPUT,
             "The vesicle would have %" PetscInt_FMT
             " particles (-geom_rho_star %g, -spam_sigma %g): at least 10 are needed",
             n, rho_star, sigma);
  PetscCheck(order != ParticleOrder::Bands || shape != Shape::Patch, comm, PETSC_ERR_USER_INPUT,
             "Option -geom_order bands applies to closed shapes (-geom_shape sphere or ellipsoid); "
             "the patch's lattice is numbered row by row");
  if (order == ParticleOrder::Bands)
    PetscCall(CheckRange(comm, "-geom_band_rows", band_rows, 0.25, 1000.0, true, true,
                         "rows of particles"));
  PetscCall(CheckRange(comm, "-geom_jitter", jitter, 0.0, 10.0, true, true, "lattice spacings"));
  PetscCall(CheckIntRange(comm, "-geom_anneal_steps", anneal_steps, 0, 100000000));
  if (anneal_steps > 0) {
    PetscCall(CheckRange(comm, "-geom_anneal_a", anneal_a, 0.0, INFINITY, false, false,
                         "um^4/(m_u us^2)"));
    PetscCall(
        CheckRange(comm, "-geom_anneal_cfl", anneal_cfl, 0.0, 0.5, false, true, "(dimensionless)"));
    PetscCall(CheckRange(comm, "-geom_anneal_damping", anneal_damping, 0.0, INFINITY, true, false,
                         "1/us"));
  }
  PetscCall(CheckIntRange(comm, "-geom_bumps", bumps, 0, 100000));
  if (bumps > 0) {
    PetscCall(CheckRange(comm, "-geom_bump_amplitude", bump_amplitude, 0.0,
                         0.1 * EquivalentRadius(), true, true,
                         "um (at most a tenth of the radius)"));
    PetscCall(CheckRange(comm, "-geom_bump_width", bump_width, 0.0, 0.5 * EquivalentRadius(), false,
                         true, "um (at most half the radius)"));
  }
  PetscCall(CheckRange(comm, "-geom_constraint_tol", constraint_tol, 0.0, 0.5 * sigma, false, true,
                       "um (at most sigma/2)"));
  PetscFunctionReturn(0);
}

double GeometryParams::Area() const {
  switch (shape) {
  case Shape::Sphere:
    return 4.0 * M_PI * radius * radius;
  case Shape::Ellipsoid: { // Knud Thomsen's formula, relative error below 1.1%
    const double p = 1.6075, a = std::pow(axes[0], p), b = std::pow(axes[1], p),
                 c = std::pow(axes[2], p);
    return 4.0 * M_PI * std::pow((a * b + a * c + b * c) / 3.0, 1.0 / p);
  }
  case Shape::Patch:
    return patch_side * patch_side;
  }
  return 0.0;
}

PetscInt GeometryParams::ParticleCount(double sigma) const {
  PetscInt n =
      n_particles > 0 ? n_particles : (PetscInt)std::llround(rho_star * Area() / (sigma * sigma));
  if (shape == Shape::Patch) { // a full lattice of nx * nx sites
    const PetscInt nx = std::max<PetscInt>(1, (PetscInt)std::llround(std::sqrt((double)n)));
    n = nx * nx;
  }
  return n;
}

double GeometryParams::EquivalentRadius() const {
  return std::sqrt(Area() / (4.0 * M_PI));
}

Vec3 SurfaceNormal(const GeometryParams &g, const Vec3 &x) {
  switch (g.shape) {
  case Shape::Sphere:
    return x.normalized();
  case Shape::Ellipsoid:
    return x.cwiseQuotient(g.axes.cwiseProduct(g.axes)).normalized();
  case Shape::Patch:
    return Vec3::UnitZ();
  }
  return Vec3::UnitZ();
}

Vec3 ProjectToSurface(const GeometryParams &g, const Vec3 &x) {
  switch (g.shape) {
  case Shape::Sphere:
    return g.radius * x.normalized();
  case Shape::Ellipsoid:
    return x / x.cwiseQuotient(g.axes).norm();
  case Shape::Patch:
    return Vec3(x.x(), x.y(), 0.0);
  }
  return x;
}

double SurfaceOffset(const GeometryParams &g, const Vec3 &x) {
  switch (g.shape) {
  case Shape::Sphere:
    return x.norm() - g.radius;
  case Shape::Ellipsoid:
    return x.norm() * (1.0 - 1.0 / x.cwiseQuotient(g.axes).norm());
  case Shape::Patch:
    return x.z();
  }
  return 0.0;
}

// Initial lattice site of global particle i (Fibonacci lattice on closed shapes, square lattice
// on the patch), jittered by a hash of (seed, i): contiguous index blocks are compact regions.
static Vec3 InitialSite(const GeometryParams &g, PetscInt n, PetscInt i) {
  const double u1 = Uniform01(g.seed, 1, i) - 0.5, u2 = Uniform01(g.seed, 2, i) - 0.5;
  const double spacing = std::sqrt(g.Area() / n);
  if (g.shape == Shape::Patch) {
    const PetscInt nx = (PetscInt)std::llround(std::sqrt((double)n));
    const double h = g.patch_side / nx;
    return Vec3((i % nx + 0.5 + g.jitter * u1) * h, (i / nx + 0.5 + g.jitter * u2) * h, 0.0);
  }
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const double z = 1.0 - (2.0 * i + 1.0) / n, r = std::sqrt(std::max(0.0, 1.0 - z * z));
  Vec3 p(r * std::cos(golden * i), r * std::sin(golden * i), z);
  if (g.shape == Shape::Ellipsoid)
    p = p.cwiseProduct(g.axes);
  else
    p *= g.radius;
  const Vec3 nrm = SurfaceNormal(g, p);
  Vec3 e1 = Vec3::UnitZ().cross(nrm);
  if (e1.norm() < 1e-8) e1 = Vec3::UnitX();
  e1.normalize();
  const Vec3 e2 = nrm.cross(e1);
  return ProjectToSurface(g, p + g.jitter * spacing * (u1 * e1 + u2 * e2));
}

PetscInt BandSize(PetscInt n, double rows) {
  // sqrt(pi N) sites go round the equator of a sphere with N sites
  return std::max<PetscInt>(8, (PetscInt)std::llround(rows * std::sqrt(M_PI * (double)n)));
}

// Lattice sites of the owned particles [begin, end) in the band order: band b holds the sites
// b B .. b B + B - 1 (a latitude band of the Fibonacci lattice) in the order of their azimuth,
// so the order is the same on any number of ranks. Each rank computes only the bands it overlaps.
static std::vector<PetscInt> BandOrderSites(const GeometryParams &g, PetscInt n, PetscInt begin,
                                            PetscInt end) {
  std::vector<PetscInt> sites(end - begin);
  if (end <= begin) return sites;
  const PetscInt band = BandSize(n, g.band_rows);
  std::vector<std::pair<double, PetscInt>> az;
  for (PetscInt b = begin / band; b <= (end - 1) / band; ++b) {
    const PetscInt lo = b * band, hi = std::min(n, lo + band);
    az.clear();
    for (PetscInt i = lo; i < hi; ++i) {
      const Vec3 p = InitialSite(g, n, i);
      az.emplace_back(std::atan2(p.y(), p.x()), i);
    }
    std::sort(az.begin(), az.end());
    for (PetscInt k = std::max(lo, begin); k < std::min(hi, end); ++k)
      sites[k - begin] = az[k - lo].second;
  }
  return sites;
}

double SurfaceBumps(const GeometryParams &g, const Vec3 &x) {
  // bump k: centre on the unit sphere (or in the patch) and amplitude in [-A, A], from the seed
  double h = 0.0;
  for (PetscInt k = 0; k < g.bumps; ++k) {
    const double u = Uniform01(g.seed, 10, k), v = Uniform01(g.seed, 11, k),
                 a = 2.0 * Uniform01(g.seed, 12, k) - 1.0;
    double d2;
    if (g.shape == Shape::Patch) {
      const Vec3 c(u * g.patch_side, v * g.patch_side, 0.0);
      Vec3 d = x - c;
      d.x() -= g.patch_side * std::round(d.x() / g.patch_side);
      d.y() -= g.patch_side * std::round(d.y() / g.patch_side);
      d.z() = 0.0;
      d2 = d.squaredNorm();
    } else {
      const double z = 2.0 * u - 1.0, r = std::sqrt(1.0 - z * z), phi = 2.0 * M_PI * v;
      const Vec3 c(r * std::cos(phi), r * std::sin(phi), z);
      d2 = (x.normalized() - c).squaredNorm() * g.EquivalentRadius() * g.EquivalentRadius();
    }
    h += a * g.bump_amplitude * std::exp(-0.5 * d2 / (g.bump_width * g.bump_width));
  }
  return h;
}

// Accelerations from the annealing pressure P = a rho^2 I with the symmetrised density: with
// (P/rho^2) = a for every pair, Eq 26 becomes a repulsive pair force.
static void AnnealForces(const ParticleSet &ps, const NeighbourList &nl, const LucyKernel &w,
                         double a, std::vector<Vec3> &acc) {
  const auto &pos = ps.pos();
  const double c = 2.0 * a * ps.mass();
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    Vec3 s = Vec3::Zero();
    for (const PetscInt *j = nl.begin(i); j != nl.end(i); ++j) {
      const Vec3 d = ps.Separation(pos[i], pos[*j]);
      s += w.dWdr_over_r(d.norm()) * d;
    }
    acc[i] = c * s;
  }
}

PetscErrorCode BuildVesicle(MPI_Comm comm, const GeometryParams &g, double sigma, ParticleSet &ps,
                            AnnealReport *report) {
  AnnealReport rep;
  PetscFunctionBeginUser;
  PetscCall(RegisterLogEvents());
  PetscCall(g.Check(comm, sigma));
  PetscCall(PetscLogEventBegin(kEvents.geometry, 0, 0, 0, 0));
  const PetscInt n = g.ParticleCount(sigma);
  Periodicity per;
  if (g.shape == Shape::Patch) per = {true, g.patch_side, g.patch_side};
  PetscCall(ps.Create(comm, n, 1.0, per));
  const bool cached = VesicleCacheApplies(g, sigma);
  bool hit = false;
  if (cached) PetscCall(LoadCachedVesicle(g, sigma, ps, report, &hit));
  if (hit) {
    PetscCall(PetscLogEventEnd(kEvents.geometry, 0, 0, 0, 0));
    PetscFunctionReturn(0);
  }
  if (g.order == ParticleOrder::Bands)
    ps.SetSites(BandOrderSites(g, n, ps.begin(), ps.end())); // closed shapes (Check)
  for (PetscInt i = 0; i < ps.owned(); ++i)
    ps.pos()[i] = InitialSite(g, n, ps.site(i));
  ps.WrapOwned();
  PetscCall(PetscLogEventEnd(kEvents.geometry, 0, 0, 0, 0));

  if (g.anneal_steps > 0) {
    PetscCall(PetscLogEventBegin(kEvents.anneal, 0, 0, 0, 0));
    LucyKernel w(sigma);
    NeighbourList nl;
    PetscCall(nl.Build(ps, sigma, 0.3 * sigma));
    const double dt = g.anneal_cfl * sigma * sigma / std::sqrt(g.anneal_a * ps.mass());
    const double decay = std::exp(-g.anneal_damping * dt);
    std::vector<Vec3> vel(ps.owned(), Vec3::Zero()), acc(ps.owned());
    // a tolerance below 1e-6 um is an exact constraint; otherwise particles move freely inside the
    // band |offset| <= tol and, at its edge, only the normal part pointing out of the band is
    // removed
    const bool exact = g.constraint_tol < 1e-6;
    auto constrain = [&](PetscInt i, Vec3 &v) {
      const Vec3 nrm = SurfaceNormal(g, ps.pos()[i]);
      const double off = SurfaceOffset(g, ps.pos()[i]), vn = v.dot(nrm);
      const double edge = (1.0 - 1e-9) * g.constraint_tol;
      if (exact || (off >= edge && vn > 0) || (off <= -edge && vn < 0)) v -= vn * nrm;
    };
    AnnealForces(ps, nl, w, g.anneal_a, acc);
    for (PetscInt i = 0; i < ps.owned(); ++i)
      constrain(i, acc[i]);
    for (PetscInt step = 0; step < g.anneal_steps; ++step) {
      for (PetscInt i = 0; i < ps.owned(); ++i) {
        vel[i] = decay * (vel[i] + 0.5 * dt * acc[i]);
        Vec3 &x = ps.pos()[i];
        x += dt * vel[i];
        if (exact || std::abs(SurfaceOffset(g, x)) > g.constraint_tol) {
          const Vec3 on = ProjectToSurface(g, x);
          x = exact ? on : on + g.constraint_tol * (x - on).normalized();
          ++rep.projections;
        }
        constrain(i, vel[i]);
      }
      ps.WrapOwned();
      bool rebuilt;
      PetscCall(nl.Update(ps, &rebuilt));
      AnnealForces(ps, nl, w, g.anneal_a, acc);
      for (PetscInt i = 0; i < ps.owned(); ++i) {
        constrain(i, acc[i]);
        vel[i] += 0.5 * dt * acc[i];
        constrain(i, vel[i]);
      }
      ++rep.steps;
    }
    double loc[2] = {0.0, 0.0}, glob[2];
    for (PetscInt i = 0; i < ps.owned(); ++i) {
      loc[0] += 0.5 * ps.mass() * vel[i].squaredNorm();
      loc[1] = std::max(loc[1], std::abs(SurfaceOffset(g, ps.pos()[i])));
    }
    PetscCallMPI(MPIU_Allreduce(&loc[0], &glob[0], 1, MPI_DOUBLE, MPI_SUM, comm));
    PetscCallMPI(MPIU_Allreduce(&loc[1], &glob[1], 1, MPI_DOUBLE, MPI_MAX, comm));
    rep.kinetic = glob[0] / n;
    rep.max_offset = glob[1];
    rep.neighbour_builds = nl.builds();
    PetscCallMPI(MPIU_Allreduce(MPI_IN_PLACE, &rep.projections, 1, MPIU_INT, MPI_SUM, comm));
    PetscCall(ps.DropGhostLayer()); // the same particle set as one read from the cache
    PetscCall(PetscLogEventEnd(kEvents.anneal, 0, 0, 0, 0));
  }
  if (g.bumps > 0 && g.bump_amplitude > 0) {
    for (PetscInt i = 0; i < ps.owned(); ++i)
      ps.pos()[i] += SurfaceBumps(g, ps.pos()[i]) * SurfaceNormal(g, ps.pos()[i]);
    double loc = 0.0;
    for (PetscInt i = 0; i < ps.owned(); ++i)
      loc = std::max(loc, std::abs(SurfaceOffset(g, ps.pos()[i])));
    PetscCallMPI(MPIU_Allreduce(&loc, &rep.max_offset, 1, MPI_DOUBLE, MPI_MAX, comm));
  }
  if (cached) PetscCall(StoreCachedVesicle(g, sigma, ps, rep));
  if (report) *report = rep;
  PetscFunctionReturn(0);
}

} // namespace spamguv
