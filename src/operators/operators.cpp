#include "spamguv/operators/operators.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/operators/cotangent.hpp"
#include "spamguv/particles/kernel.hpp"

#include <algorithm>
#include <cmath>

namespace spamguv {

const std::vector<std::string> &LaplacianNames() {
  static const std::vector<std::string> names = {"seed", "brookshaw", "corrected", "cotangent"};
  return names;
}
static const std::vector<std::string> kNormalNames = {"fit", "exact"};

PetscErrorCode SpamParams::SetFromOptions(MPI_Comm comm) {
  int lap = (int)laplacian, nrm = (int)normals;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "SPAM operators", "spamguv");
  PetscCall(PetscOptionsReal("-spam_sigma", "Kernel cutoff sigma (Table 1) [um]", nullptr, sigma,
                             &sigma, nullptr));
  PetscCall(OptionsEnumByName(
      PetscOptionsObject, "-spam_laplacian",
      "Laplacian: seed (Eqs 34, 38), brookshaw, corrected or cotangent (docs/theory.md)",
      LaplacianNames(), &lap, nullptr));
  PetscCall(PetscOptionsReal("-spam_corrected_neighbours",
                             "Mean neighbour count in the support of the corrected operator [-]",
                             nullptr, corrected_neighbours, &corrected_neighbours, nullptr));
  PetscCall(PetscOptionsReal(
      "-spam_corrected_support",
      "Support radius of the corrected operator, 0: from -spam_corrected_neighbours [sigma]",
      nullptr, corrected_support, &corrected_support, nullptr));
  PetscCall(PetscOptionsInt("-spam_corrected_degree",
                            "Polynomial degree of the corrected operator [-]", nullptr,
                            corrected_degree, &corrected_degree, nullptr));
  PetscCall(PetscOptionsReal("-spam_skin", "Verlet skin of the neighbour lists [sigma]", nullptr,
                             skin, &skin, nullptr));
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-spam_normals",
                              "Local normals: fit (local quadric) or exact (ideal shape)",
                              kNormalNames, &nrm, nullptr));
  PetscOptionsEnd();
  laplacian = (LaplacianType)lap;
  normals = (NormalSource)nrm;
  PetscFunctionReturn(0);
}

PetscErrorCode SpamParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckPositive(comm, "-spam_sigma", sigma, "um"));
  PetscCall(CheckRange(comm, "-spam_corrected_support", corrected_support, 0.0, 10.0, true, true,
                       "sigma (0: from -spam_corrected_neighbours)"));
  PetscCall(CheckRange(comm, "-spam_corrected_neighbours", corrected_neighbours, 6.0, 500.0, true,
                       true, "(count)"));
  PetscCall(CheckIntRange(comm, "-spam_corrected_degree", corrected_degree, 2, 4));
  PetscCall(CheckRange(comm, "-spam_skin", skin, 0.0, 2.0, true, true, "sigma"));
  PetscFunctionReturn(0);
}

SpamSurface::~SpamSurface() {
  MatDestroy(&g_);
  MatDestroy(&d_);
  VecDestroy(&lumped_);
  VecDestroy(&rho_);
  VecDestroy(&normal_);
  VecDestroy(&h_);
}

PetscErrorCode SpamSurface::Setup(ParticleSet &ps, const SpamParams &params,
                                  const GeometryParams &geom, const CurvatureParams *curv) {
  PetscFunctionBeginUser;
  PetscCall(RegisterLogEvents());
  PetscCall(params.Check(ps.comm()));
  if (curv) PetscCall(curv->Check(ps.comm()));
  ps_ = &ps;
  params_ = params;
  const double s = params.sigma, skin = params.skin * s;
  fit_radius_ = (curv ? curv->width : 3.0) * s;
  support_ = params.corrected_support > 0
                 ? params.corrected_support * s
                 : std::sqrt(params.corrected_neighbours * geom.Area() / (M_PI * ps.size()));
  const double op_radius = params.laplacian == LaplacianType::Corrected ? std::max(s, support_) : s;
  // the wider list first: it sets the ghost layer that the narrower one reuses
  PetscCall(nl_wide_.Build(ps, std::max(fit_radius_, op_radius), skin));
  PetscCall(nl_.Build(ps, op_radius, skin));
  PetscCheck(!nl_wide_.Stale(ps), ps.comm(), PETSC_ERR_PLIB, "Neighbour lists out of step");
  // an isolated particle has a zero row in the kernel Laplacians (its phi never moves) and makes
  // the density estimator of the curvature divide by zero
  if (params.laplacian == LaplacianType::Seed || params.laplacian == LaplacianType::Brookshaw) {
    PetscInt min_nb;
    PetscCall(MinNeighbours(s, &min_nb));
    PetscCheck(min_nb >= kMinNeighbours, ps.comm(), PETSC_ERR_USER_INPUT,
               "A particle has %" PetscInt_FMT
               " neighbours within -spam_sigma %g um; -spam_laplacian %s needs at least %d "
               "for every particle. Remedy: more particles (-geom_n, -geom_rho_star; rho* = N "
               "sigma^2 / A = 2 gives about 6) "
               "or a larger -spam_sigma",
               min_nb, s, params.laplacian == LaplacianType::Seed ? "seed" : "brookshaw",
               (int)kMinNeighbours);
  }
  PetscCall(VecDestroy(&rho_));
  PetscCall(ps.CreateField("rho", &rho_));
  PetscCall(VecDestroy(&normal_));
  PetscCall(ps.CreateVectorField("normal", &normal_));
  PetscCall(VecDestroy(&h_));
  if (curv) PetscCall(ps.CreateField("H", &h_));
  PetscCall(ComputeFields(geom, curv));
  if (curv) {
    PetscReal lo, hi, sum; // a NaN anywhere makes the 1-norm NaN; min and max may skip it
    PetscCall(VecNorm(h_, NORM_1, &sum));
    PetscCall(VecRange(h_, &lo, &hi));
    PetscCheck(std::isfinite(sum), ps.comm(), PETSC_ERR_USER_INPUT,
               "The curvature estimate is not finite (H in [%g, %g] 1/um) with -curv_estimator on "
               "this vesicle; "
               "Remedy: more particles (-geom_n, -geom_rho_star) or a wider -curv_width",
               (double)lo, (double)hi);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::Refresh(const GeometryParams &geom, const CurvatureParams *curv,
                                    bool *pattern_changed) {
  ParticleSet &ps = *ps_;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.refill, 0, 0, 0, 0));
  bool rebuilt;
  PetscCall(nl_wide_.NeedsRebuild(ps, &rebuilt));
  if (rebuilt || nl_wide_.Stale(ps) || nl_.Stale(ps)) {
    // one new ghost layer for both lists, built from the current positions
    PetscCall(ps.BuildGhostLayer(std::max(ps.halo(), nl_wide_.reach())));
    PetscCall(nl_wide_.Build(ps, nl_wide_.cutoff(), params_.skin * params_.sigma));
    PetscCall(nl_.Build(ps, nl_.cutoff(), params_.skin * params_.sigma));
  } else {
    PetscCall(ps.RefreshGhosts());
  }
  PetscCall(ComputeFields(geom, curv));
  std::vector<PetscInt> off, gid;
  SigmaPattern(off, gid);
  int differs = off != pattern_offset_ || gid != pattern_gid_, any;
  PetscCallMPI(MPIU_Allreduce(&differs, &any, 1, MPI_INT, MPI_LOR, ps.comm()));
  *pattern_changed = any;
  PetscCall(PetscLogEventEnd(kEvents.refill, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

// Global indices of the pairs closer than sigma, row by row: the pattern of the assembled
// operators.
void SpamSurface::SigmaPattern(std::vector<PetscInt> &offset, std::vector<PetscInt> &gid) const {
  const ParticleSet &ps = *ps_;
  offset.assign(1, 0);
  gid.clear();
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j)
      if (ps.Separation(ps.pos()[i], ps.pos()[*j]).norm() < params_.sigma)
        gid.push_back(ps.gid(*j));
    offset.push_back((PetscInt)gid.size());
  }
}

PetscErrorCode SpamSurface::ComputeFields(const GeometryParams &geom, const CurvatureParams *curv) {
  const ParticleSet &ps = *ps_;
  const double s = params_.sigma;
  const LucyKernel w(s);
  const auto &pos = ps.pos();
  PetscScalar *a;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(rho_, &a));
  area_.resize(ps.owned());
  for (PetscInt i = 0; i < ps.owned(); ++i) { // Eq 21
    double rho = ps.mass() * w.W(0.0);
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j)
      rho += ps.mass() * w.W(ps.Separation(pos[i], pos[*j]).norm());
    a[i] = rho;
    area_[i] = ps.mass() / rho;
  }
  PetscCall(VecRestoreArray(rho_, &a));
  PetscCall(ps.GatherScalar(rho_, rho_l_));

  std::vector<LocalSurface> fit;
  PetscCall(FitLocalSurfaces(ps, nl_wide_, fit_radius_, fit));
  PetscCall(VecGetArray(normal_, &a));
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    const Vec3 n =
        params_.normals == NormalSource::Exact ? SurfaceNormal(geom, pos[i]) : fit[i].normal;
    for (int d = 0; d < 3; ++d)
      a[3 * i + d] = n[d];
  }
  PetscCall(VecRestoreArray(normal_, &a));
  PetscCall(ps.GatherVector(normal_, normal_l_));
  if (curv)
    PetscCall(ComputeCurvature(ps, nl_wide_, curv->width * s, *curv, fit, geom.EquivalentRadius(),
                               h_, &curv_report_));
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::NeighbourStats(double *mean, PetscInt *min, PetscInt *max) const {
  const auto &pos = ps_->pos();
  long loc[2] = {0, 0}, glob[2];
  PetscInt lo = PETSC_MAX_INT, hi = 0;
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps_->owned(); ++i) {
    PetscInt c = 0;
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j)
      if (ps_->Separation(pos[i], pos[*j]).norm() < params_.sigma) ++c;
    loc[0] += c;
    lo = std::min(lo, c);
    hi = std::max(hi, c);
  }
  loc[1] = ps_->owned();
  PetscCallMPI(MPIU_Allreduce(loc, glob, 2, MPI_LONG, MPI_SUM, ps_->comm()));
  PetscCallMPI(MPIU_Allreduce(&lo, min, 1, MPIU_INT, MPI_MIN, ps_->comm()));
  PetscCallMPI(MPIU_Allreduce(&hi, max, 1, MPIU_INT, MPI_MAX, ps_->comm()));
  *mean = (double)glob[0] / glob[1];
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::MinNeighbours(double radius, PetscInt *min) const {
  PetscInt lo = PETSC_MAX_INT;
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps_->owned(); ++i) {
    PetscInt c = 0;
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j)
      if (ps_->Separation(ps_->pos()[i], ps_->pos()[*j]).norm() < radius) ++c;
    lo = std::min(lo, c);
  }
  PetscCallMPI(MPIU_Allreduce(&lo, min, 1, MPIU_INT, MPI_MIN, ps_->comm()));
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::CorrectedAvailable(bool *ok) const {
  const double h = support_;
  const PetscInt p = params_.corrected_degree, nb = (p + 1) * (p + 2) / 2;
  PetscInt min;
  PetscFunctionBeginUser;
  *ok = false;
  if (nl_.cutoff() < h * (1 - 1e-12)) PetscFunctionReturn(0);
  PetscCall(MinNeighbours(h, &min));
  *ok = min + 1 >= nb + 2;
  PetscFunctionReturn(0);
}

// Creates a parallel AIJ matrix whose row blocks (row_dof rows per particle) couple a particle to
// itself and to its neighbours closer than the operator radius (col_dof columns each).
PetscErrorCode SpamSurface::Preallocated(PetscInt row_dof, PetscInt col_dof, double radius,
                                         Mat *a) const {
  const ParticleSet &ps = *ps_;
  const auto &pos = ps.pos();
  std::vector<PetscInt> dnz(row_dof * ps.owned()), onz(row_dof * ps.owned());
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    PetscInt d = 1, o = 0;
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j) {
      if (ps.Separation(pos[i], pos[*j]).norm() >= radius) continue;
      (*j < ps.owned() ? d : o) += 1;
    }
    for (PetscInt r = 0; r < row_dof; ++r) {
      dnz[row_dof * i + r] = d * col_dof;
      onz[row_dof * i + r] = o * col_dof;
    }
  }
  PetscCall(MatCreateAIJ(ps.comm(), row_dof * ps.owned(), col_dof * ps.owned(), row_dof * ps.size(),
                         col_dof * ps.size(), 0, dnz.data(), 0, onz.data(), a));
  PetscCall(MatSetOption(*a, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::AssembleDensity(Mat *out) const {
  const ParticleSet &ps = *ps_;
  const LucyKernel w(params_.sigma);
  std::vector<PetscInt> cols;
  std::vector<double> vals;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.assemble, 0, 0, 0, 0));
  PetscCall(Preallocated(1, 1, params_.sigma, out));
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    const PetscInt row = ps.gid(i);
    cols.assign(1, row);
    vals.assign(1, ps.mass() * w.W(0.0));
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j) {
      const double r = ps.Separation(ps.pos()[i], ps.pos()[*j]).norm();
      if (r >= params_.sigma) continue;
      cols.push_back(ps.gid(*j));
      vals.push_back(ps.mass() * w.W(r));
    }
    PetscCall(MatSetValues(*out, 1, &row, (PetscInt)cols.size(), cols.data(), vals.data(),
                           INSERT_VALUES));
  }
  PetscCall(MatAssemblyBegin(*out, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(*out, MAT_FINAL_ASSEMBLY));
  PetscCall(PetscObjectSetName((PetscObject)*out, "density"));
  PetscCall(PetscLogEventEnd(kEvents.assemble, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::FillGradient(Mat out) const {
  const ParticleSet &ps = *ps_;
  const LucyKernel w(params_.sigma);
  const double m = ps.mass();
  std::vector<PetscInt> cols;
  std::vector<double> vals; // row-major 3 x ncols
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    const Vec3 &ni = normal_l_[i];
    const Mat3 proj = Mat3::Identity() - ni * ni.transpose();
    std::vector<Vec3> coef(1, Vec3::Zero());
    cols.assign(1, ps.gid(i));
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j) {
      const Vec3 d = ps.Separation(ps.pos()[i], ps.pos()[*j]);
      const double r = d.norm();
      if (r >= params_.sigma) continue;
      const Vec3 c =
          m / (0.5 * (rho_l_[i] + rho_l_[*j])) * (proj * (-w.dWdr_over_r(r) * d)); // Eq 34
      coef.push_back(c);
      coef[0] -= c;
      cols.push_back(ps.gid(*j));
    }
    const PetscInt nc = (PetscInt)cols.size();
    vals.resize(3 * nc);
    for (PetscInt k = 0; k < nc; ++k)
      for (int d = 0; d < 3; ++d)
        vals[d * nc + k] = coef[k][d];
    const PetscInt rows[3] = {3 * ps.gid(i), 3 * ps.gid(i) + 1, 3 * ps.gid(i) + 2};
    PetscCall(MatSetValues(out, 3, rows, nc, cols.data(), vals.data(), INSERT_VALUES));
  }
  PetscCall(MatAssemblyBegin(out, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(out, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

// Preallocates on the sigma pattern and fills with fill (a Fill* member), logged as assembly.
PetscErrorCode SpamSurface::Assembled(PetscInt row_dof, PetscInt col_dof,
                                      PetscErrorCode (SpamSurface::*fill)(Mat) const,
                                      const char name[], Mat *out) const {
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.assemble, 0, 0, 0, 0));
  PetscCall(Preallocated(row_dof, col_dof, params_.sigma, out));
  PetscCall((this->*fill)(*out));
  PetscCall(PetscObjectSetName((PetscObject)*out, name));
  PetscCall(PetscLogEventEnd(kEvents.assemble, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::AssembleGradient(Mat *out) const {
  return Assembled(3, 1, &SpamSurface::FillGradient, "gradient", out);
}

PetscErrorCode SpamSurface::FillDivergence(Mat out) const {
  const ParticleSet &ps = *ps_;
  const LucyKernel w(params_.sigma);
  const double m = ps.mass();
  std::vector<PetscInt> cols;
  std::vector<double> vals;
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    Vec3 self = Vec3::Zero();
    cols.assign(3, 0);
    vals.assign(3, 0.0);
    for (int d = 0; d < 3; ++d)
      cols[d] = 3 * ps.gid(i) + d;
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j) {
      const Vec3 d = ps.Separation(ps.pos()[i], ps.pos()[*j]);
      const double r = d.norm();
      if (r >= params_.sigma) continue;
      // pair-averaged normal keeps the projected kernel gradient antisymmetric, so 1^T D = 0
      const Vec3 nij = (normal_l_[i] + normal_l_[*j]).normalized();
      Vec3 g = -w.dWdr_over_r(r) * d;
      g -= g.dot(nij) * nij;
      const Vec3 c = m / (0.5 * (rho_l_[i] + rho_l_[*j])) * g; // Eq 38
      self += c;
      for (int k = 0; k < 3; ++k) {
        cols.push_back(3 * ps.gid(*j) + k);
        vals.push_back(c[k]);
      }
    }
    for (int k = 0; k < 3; ++k)
      vals[k] = self[k];
    const PetscInt row = ps.gid(i);
    PetscCall(
        MatSetValues(out, 1, &row, (PetscInt)cols.size(), cols.data(), vals.data(), INSERT_VALUES));
  }
  PetscCall(MatAssemblyBegin(out, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(out, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::AssembleDivergence(Mat *out) const {
  return Assembled(1, 3, &SpamSurface::FillDivergence, "divergence", out);
}

// Weighted least squares on the tangent plane: fit a polynomial of the configured degree to the
// values at the particle and its neighbours; the Laplacian (trace of the Hessian) and gradient at
// the particle are linear in those values. Exact for polynomials of that degree in the plane.
PetscErrorCode SpamSurface::CorrectedWeights(PetscInt i, std::vector<PetscInt> &cols,
                                             std::vector<double> &lap,
                                             std::vector<Vec3> &grad) const {
  const ParticleSet &ps = *ps_;
  const double h = support_;
  const LucyKernel w(h);
  const int p = (int)params_.corrected_degree;
  const Vec3 &n = normal_l_[i];
  Vec3 e1 = std::abs(n.x()) < 0.9 ? Vec3::UnitX().cross(n) : Vec3::UnitY().cross(n);
  e1.normalize();
  const Vec3 e2 = n.cross(e1);
  std::vector<std::pair<int, int>> mono;
  for (int deg = 0; deg <= p; ++deg)
    for (int a = deg; a >= 0; --a)
      mono.emplace_back(a, deg - a);
  const int nb = (int)mono.size();
  std::vector<double> tx(1, 0.0), ty(1, 0.0), wt(1, w.W(0.0));
  cols.assign(1, i);
  for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j) {
    const Vec3 d = ps.Separation(ps.pos()[i], ps.pos()[*j]);
    const double r = d.norm();
    if (r >= h) continue;
    cols.push_back(*j);
    tx.push_back(d.dot(e1) / h);
    ty.push_back(d.dot(e2) / h);
    wt.push_back(w.W(r));
  }
  const int np = (int)cols.size();
  PetscFunctionBeginUser;
  PetscCheck(nl_.cutoff() >= h * (1 - 1e-12), PETSC_COMM_SELF, PETSC_ERR_ARG_WRONGSTATE,
             "Surface was set up without the corrected operator's support (use -spam_laplacian "
             "corrected)");
  PetscCheck(np >= nb + 2, PETSC_COMM_SELF, PETSC_ERR_USER_INPUT,
             "The corrected operator of degree %d needs at least %d neighbours within "
             "%g um, particle %" PetscInt_FMT " has %d: raise -spam_corrected_neighbours",
             p, nb + 1, h, ps.gid(i), np - 1);
  Eigen::MatrixXd b(np, nb);
  for (int k = 0; k < np; ++k)
    for (int c = 0; c < nb; ++c)
      b(k, c) = std::pow(tx[k], mono[c].first) * std::pow(ty[k], mono[c].second);
  const Eigen::Map<const Eigen::VectorXd> wv(wt.data(), np);
  const Eigen::MatrixXd gram = b.transpose() * wv.asDiagonal() * b;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(gram);
  const double rcond = ldlt.rcond();
  PetscCheck(ldlt.info() == Eigen::Success && rcond > 1e-12, PETSC_COMM_SELF, PETSC_ERR_USER_INPUT,
             "The corrected operator's least-squares fit is singular at particle %" PetscInt_FMT
             " (%d neighbours, rcond %g): raise -spam_corrected_neighbours or lower "
             "-spam_corrected_degree",
             ps.gid(i), np - 1, rcond);
  Eigen::VectorXd e_lap = Eigen::VectorXd::Zero(nb), e_x = e_lap, e_y = e_lap;
  for (int c = 0; c < nb; ++c) {
    if (mono[c] == std::make_pair(2, 0) || mono[c] == std::make_pair(0, 2))
      e_lap[c] = 2.0 / (h * h);
    if (mono[c] == std::make_pair(1, 0)) e_x[c] = 1.0 / h;
    if (mono[c] == std::make_pair(0, 1)) e_y[c] = 1.0 / h;
  }
  const Eigen::VectorXd yl = b * ldlt.solve(e_lap), yx = b * ldlt.solve(e_x),
                        yy = b * ldlt.solve(e_y);
  lap.resize(np);
  grad.resize(np);
  double sum = 0.0;
  Vec3 gsum = Vec3::Zero();
  for (int k = 1; k < np; ++k) {
    lap[k] = wt[k] * yl[k];
    grad[k] = wt[k] * (yx[k] * e1 + yy[k] * e2);
    sum += lap[k];
    gsum += grad[k];
  }
  lap[0] = -sum; // exact zero row sums: constants are in the fitted space
  grad[0] = -gsum;
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::AssembleCorrectedGradient(Mat *out) const {
  const ParticleSet &ps = *ps_;
  std::vector<PetscInt> cols, gcols;
  std::vector<double> lap, vals;
  std::vector<Vec3> grad;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.assemble, 0, 0, 0, 0));
  PetscCall(Preallocated(3, 1, support_, out));
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    PetscCall(CorrectedWeights(i, cols, lap, grad));
    const PetscInt nc = (PetscInt)cols.size();
    gcols.resize(nc);
    vals.resize(3 * nc);
    for (PetscInt k = 0; k < nc; ++k) {
      gcols[k] = ps.gid(cols[k]);
      for (int d = 0; d < 3; ++d)
        vals[d * nc + k] = grad[k][d];
    }
    const PetscInt rows[3] = {3 * ps.gid(i), 3 * ps.gid(i) + 1, 3 * ps.gid(i) + 2};
    PetscCall(MatSetValues(*out, 3, rows, nc, gcols.data(), vals.data(), INSERT_VALUES));
  }
  PetscCall(MatAssemblyBegin(*out, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(*out, MAT_FINAL_ASSEMBLY));
  PetscCall(PetscObjectSetName((PetscObject)*out, "corrected_gradient"));
  PetscCall(PetscLogEventEnd(kEvents.assemble, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

// 2 sum_j m/rho_ij (phi_j - phi_i) |dW/dr| / r
PetscErrorCode SpamSurface::FillBrookshaw(Mat out) const {
  const ParticleSet &ps = *ps_;
  const LucyKernel w(params_.sigma);
  std::vector<PetscInt> cols;
  std::vector<double> vals;
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    cols.assign(1, ps.gid(i));
    vals.assign(1, 0.0);
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j) {
      const double r = ps.Separation(ps.pos()[i], ps.pos()[*j]).norm();
      if (r >= params_.sigma) continue;
      const double c = -2.0 * ps.mass() / (0.5 * (rho_l_[i] + rho_l_[*j])) * w.dWdr_over_r(r);
      cols.push_back(ps.gid(*j));
      vals.push_back(c);
      vals[0] -= c;
    }
    const PetscInt row = ps.gid(i);
    PetscCall(
        MatSetValues(out, 1, &row, (PetscInt)cols.size(), cols.data(), vals.data(), INSERT_VALUES));
  }
  PetscCall(MatAssemblyBegin(out, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(out, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::RefillLaplacian(LaplacianType type, Mat lap) const {
  PetscFunctionBeginUser;
  PetscCheck(refill_, ps_->comm(), PETSC_ERR_ARG_WRONGSTATE,
             "Refills need EnableRefill() before Setup");
  PetscCall(PetscLogEventBegin(kEvents.refill, 0, 0, 0, 0));
  switch (type) {
  case LaplacianType::Seed:
    PetscCheck(g_ && d_, ps_->comm(), PETSC_ERR_ARG_WRONGSTATE,
               "Refill of a seed Laplacian that was not assembled here");
    PetscCall(FillGradient(g_));
    PetscCall(FillDivergence(d_));
    PetscCall(MatMatMult(d_, g_, MAT_REUSE_MATRIX, PETSC_DEFAULT, &lap));
    break;
  case LaplacianType::Brookshaw:
    PetscCall(FillBrookshaw(lap));
    break;
  default:
    SETERRQ(ps_->comm(), PETSC_ERR_SUP, "The %s Laplacian has no refill path: assemble it anew",
            LaplacianNames()[(int)type].c_str());
  }
  PetscCall(PetscLogEventEnd(kEvents.refill, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode SpamSurface::AssembleLaplacian(LaplacianType type, Mat *out) const {
  const ParticleSet &ps = *ps_;
  PetscFunctionBeginUser;
  switch (type) {
  case LaplacianType::Seed: { // divergence of the gradient (Eqs 34, 38, 39, 40)
    Mat g, d;
    PetscCall(AssembleGradient(&g));
    PetscCall(AssembleDivergence(&d));
    PetscCall(PetscLogEventBegin(kEvents.assemble, 0, 0, 0, 0));
    PetscCall(MatMatMult(d, g, MAT_INITIAL_MATRIX, PETSC_DEFAULT, out));
    PetscCall(PetscLogEventEnd(kEvents.assemble, 0, 0, 0, 0));
    if (refill_) { // kept for refills of the product on the same pattern
      PetscCall(MatDestroy(&g_));
      PetscCall(MatDestroy(&d_));
      g_ = g;
      d_ = d;
    } else { // nor the product's data for a reuse (a fifth of a static run's memory)
      PetscCall(MatDestroy(&g));
      PetscCall(MatDestroy(&d));
      PetscCall(MatProductClear(*out));
    }
    break;
  }
  case LaplacianType::Brookshaw: { // 2 sum_j m/rho_ij (phi_j - phi_i) |dW/dr| / r
    PetscCall(PetscLogEventBegin(kEvents.assemble, 0, 0, 0, 0));
    PetscCall(Preallocated(1, 1, params_.sigma, out));
    PetscCall(FillBrookshaw(*out));
    PetscCall(PetscLogEventEnd(kEvents.assemble, 0, 0, 0, 0));
    break;
  }
  case LaplacianType::Corrected: {
    std::vector<PetscInt> cols, gcols;
    std::vector<double> lap;
    std::vector<Vec3> grad;
    PetscCall(PetscLogEventBegin(kEvents.assemble, 0, 0, 0, 0));
    PetscCall(Preallocated(1, 1, support_, out));
    for (PetscInt i = 0; i < ps.owned(); ++i) {
      PetscCall(CorrectedWeights(i, cols, lap, grad));
      gcols.resize(cols.size());
      for (size_t k = 0; k < cols.size(); ++k)
        gcols[k] = ps.gid(cols[k]);
      const PetscInt row = ps.gid(i);
      PetscCall(MatSetValues(*out, 1, &row, (PetscInt)gcols.size(), gcols.data(), lap.data(),
                             INSERT_VALUES));
    }
    PetscCall(MatAssemblyBegin(*out, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(*out, MAT_FINAL_ASSEMBLY));
    PetscCall(PetscLogEventEnd(kEvents.assemble, 0, 0, 0, 0));
    break;
  }
  case LaplacianType::Cotangent:
    if (!lumped_) PetscCall(ps.CreateField("lumped_area", &lumped_));
    PetscCall(AssembleCotangentLaplacian(ps, out, lumped_));
    break;
  default:
    SETERRQ(ps.comm(), PETSC_ERR_SUP, "Unknown Laplacian type");
  }
  if (type != LaplacianType::Cotangent) PetscCall(VecDestroy(&lumped_));
  if (refill_) SigmaPattern(pattern_offset_, pattern_gid_);
  PetscCall(PetscObjectSetName((PetscObject)*out, LaplacianNames()[(int)type].c_str()));
  PetscFunctionReturn(0);
}

} // namespace spamguv
