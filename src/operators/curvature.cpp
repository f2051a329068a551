#include "spamguv/operators/curvature.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/particles/kernel.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace spamguv {

static const std::vector<std::string> kEstimatorNames = {"density", "quadric"};

PetscErrorCode CurvatureParams::SetFromOptions(MPI_Comm comm) {
  int e = (int)estimator;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Curvature", "spamguv");
  PetscCall(OptionsEnumByName(
      PetscOptionsObject, "-curv_estimator",
      "Curvature estimator: density (H = Omega lap rho, Eq 45) or quadric (local fit)",
      kEstimatorNames, &e, nullptr));
  PetscCall(PetscOptionsReal("-curv_width",
                             "Kernel width sigma_c of the curvature estimators [sigma]", nullptr,
                             width, &width, nullptr));
  PetscCall(PetscOptionsReal("-curv_omega",
                             "Omega of H = Omega lap(rho), 0: calibrated by Eq 45 [um^4/m_u]",
                             nullptr, omega, &omega, nullptr));
  PetscOptionsEnd();
  estimator = (CurvatureEstimator)e;
  PetscFunctionReturn(0);
}

PetscErrorCode CurvatureParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckRange(comm, "-curv_width", width, 1.0, 10.0, true, true, "sigma"));
  PetscCall(CheckRange(comm, "-curv_omega", omega, 0.0, INFINITY, true, false,
                       "um^4/m_u (0: calibrate)"));
  PetscFunctionReturn(0);
}

PetscErrorCode FitLocalSurfaces(const ParticleSet &ps, const NeighbourList &nl, double radius,
                                std::vector<LocalSurface> &fit) {
  Vec3 centroid;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.curvature, 0, 0, 0, 0));
  PetscCall(ps.Centroid(&centroid));
  const LucyKernel w(radius);
  const auto &pos = ps.pos();
  fit.assign(ps.owned(), LocalSurface{});
  std::vector<Vec3> d;
  std::vector<double> wt;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    d.assign(1, Vec3::Zero());
    wt.assign(1, w.W(0.0));
    for (const PetscInt *j = nl.begin(i); j != nl.end(i); ++j) {
      const Vec3 s = ps.Separation(pos[i], pos[*j]);
      const double r = s.norm();
      if (r >= radius) continue;
      d.push_back(s);
      wt.push_back(w.W(r));
    }
    Vec3 mean = Vec3::Zero();
    double wsum = 0.0;
    for (size_t k = 0; k < d.size(); ++k) {
      mean += wt[k] * d[k];
      wsum += wt[k];
    }
    mean /= wsum;
    Mat3 cov = Mat3::Zero();
    for (size_t k = 0; k < d.size(); ++k)
      cov += wt[k] * (d[k] - mean) * (d[k] - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
    Vec3 e3 = es.eigenvectors().col(0);
    const Vec3 outward = ps.periodicity().on ? Vec3::UnitZ() : Vec3(pos[i] - centroid);
    if (e3.dot(outward) < 0) e3 = -e3;
    const Vec3 e1 = es.eigenvectors().col(2).normalized();
    const Vec3 e2 = e3.cross(e1);
    if (d.size() < 6) { // too few points for a quadric: keep the plane
      fit[i].normal = e3;
      continue;
    }
    Eigen::Matrix<double, Eigen::Dynamic, 6> b(d.size(), 6);
    Eigen::VectorXd z(d.size());
    for (size_t k = 0; k < d.size(); ++k) {
      const double x = d[k].dot(e1) / radius, y = d[k].dot(e2) / radius, sw = std::sqrt(wt[k]);
      b.row(k) << sw, sw * x, sw * y, sw * x * x, sw * x * y, sw * y * y;
      z[k] = sw * d[k].dot(e3) / radius;
    }
    const Eigen::Matrix<double, 6, 1> c = b.colPivHouseholderQr().solve(z);
    const double fx = c[1], fy = c[2], fxx = 2 * c[3] / radius, fxy = c[4] / radius,
                 fyy = 2 * c[5] / radius;
    const double g = 1.0 + fx * fx + fy * fy;
    fit[i].normal = (e3 - fx * e1 - fy * e2).normalized();
    fit[i].mean =
        ((1 + fy * fy) * fxx - 2 * fx * fy * fxy + (1 + fx * fx) * fyy) / std::pow(g, 1.5);
  }
  PetscCall(PetscLogEventEnd(kEvents.curvature, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode ComputeCurvature(const ParticleSet &ps, const NeighbourList &nl, double radius,
                                const CurvatureParams &params, const std::vector<LocalSurface> &fit,
                                double equivalent_radius, Vec h, CurvatureReport *report) {
  CurvatureReport rep;
  Vec chi, rhoc;
  std::vector<Vec3> chi_l;
  std::vector<double> rho_l, lap(ps.owned());
  PetscScalar *a;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.curvature, 0, 0, 0, 0));
  const LucyKernel w(radius);
  const auto &pos = ps.pos();
  const double m = ps.mass();
  // grad rho (Eq 31 with phi = 1) in the full embedding space: it points along the inward normal
  PetscCall(ps.CreateVectorField("grad_rho_c", &chi));
  PetscCall(ps.CreateField("rho_c", &rhoc));
  PetscCall(VecGetArray(chi, &a));
  PetscScalar *r;
  PetscCall(VecGetArray(rhoc, &r));
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    Vec3 g = Vec3::Zero();
    double rho = m * w.W(0.0);
    for (const PetscInt *j = nl.begin(i); j != nl.end(i); ++j) {
      const Vec3 s = ps.Separation(pos[i], pos[*j]);
      const double dist = s.norm();
      g -= m * w.dWdr_over_r(dist) * s;
      rho += m * w.W(dist);
    }
    for (int k = 0; k < 3; ++k)
      a[3 * i + k] = g[k];
    r[i] = rho;
  }
  PetscCall(VecRestoreArray(rhoc, &r));
  PetscCall(VecRestoreArray(chi, &a));
  PetscCall(ps.GatherVector(chi, chi_l));
  PetscCall(ps.GatherScalar(rhoc, rho_l));
  double loc = 0.0, glob;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    double s = 0.0;
    for (const PetscInt *j = nl.begin(i); j != nl.end(i); ++j) {
      const Vec3 d = ps.Separation(pos[i], pos[*j]);
      const Vec3 grad_w = -w.dWdr_over_r(d.norm()) * d;
      s += m / rho_l[*j] * (chi_l[*j] - chi_l[i]).dot(grad_w);
    }
    lap[i] = s;
    loc += s;
  }
  PetscCallMPI(MPIU_Allreduce(&loc, &glob, 1, MPI_DOUBLE, MPI_SUM, ps.comm()));
  rep.mean_lap_rho = glob / ps.size();
  rep.apparent_radius = -2.0 / rep.mean_lap_rho;
  rep.omega = params.omega > 0 ? params.omega : -2.0 / (equivalent_radius * rep.mean_lap_rho);
  PetscCall(VecGetArray(h, &a));
  for (PetscInt i = 0; i < ps.owned(); ++i)
    a[i] = params.estimator == CurvatureEstimator::Density ? rep.omega * lap[i] : fit[i].mean;
  PetscCall(VecRestoreArray(h, &a));
  PetscInt n;
  PetscCall(VecGetSize(h, &n));
  PetscCall(VecSum(h, &rep.mean_h));
  rep.mean_h /= n;
  PetscCall(VecMin(h, nullptr, &rep.min_h));
  PetscCall(VecMax(h, nullptr, &rep.max_h));
  Vec dev;
  PetscCall(VecDuplicate(h, &dev));
  PetscCall(VecCopy(h, dev));
  PetscCall(VecShift(dev, -rep.mean_h));
  PetscCall(VecNorm(dev, NORM_2, &rep.rms_dev_h));
  rep.rms_dev_h /= std::sqrt((double)n);
  PetscCall(VecDestroy(&dev));
  PetscCall(VecDestroy(&chi));
  PetscCall(VecDestroy(&rhoc));
  if (report) *report = rep;
  PetscCall(PetscLogEventEnd(kEvents.curvature, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

} // namespace spamguv
