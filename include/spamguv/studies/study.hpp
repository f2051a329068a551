// Verification studies driven from the command line (-study NAME).
#pragma once

#include "spamguv/operators/operators.hpp"
#include "spamguv/timestepping/composition.hpp"

namespace spamguv {

/// Legendre polynomial P_l(x).
double Legendre(int l, double x);

/// Test mode number k: Y_l^0 about a tilted axis on the sphere (eigenvalue -l(l+1)/R^2),
/// cos(2 pi k x / L) on the patch (eigenvalue -(2 pi k / L)^2). Not eigenfunctions on an ellipsoid.
struct TestMode {
  int k;
  double lambda; ///< exact eigenvalue of the Laplace-Beltrami operator [1/um^2]
};
TestMode MakeMode(const GeometryParams &g, int k);
double ModeValue(const GeometryParams &g, int k, const Vec3 &x);

struct ModeError {
  double pointwise = 0.0; ///< || L f - lambda f ||_V / || lambda f ||_V
  double rayleigh = 0.0;  ///< | (f, L f)_V / (f, f)_V - lambda | / | lambda |
  double rq = 0.0;        ///< the Rayleigh quotient itself [1/um^2]
};

/// Errors of the assembled Laplacian lap on mode k, with area weights V_i = m / rho_i.
PetscErrorCode LaplacianModeError(const SpamSurface &s, const GeometryParams &g, Mat lap, int k,
                                  ModeError *err);

/// -study bench: neighbour-search throughput and operator-assembly times over -bench_n.
PetscErrorCode RunSpamBenchmark(MPI_Comm comm);

/// -study laplacian: table of operator errors over -study_n and -study_rho_star lists.
PetscErrorCode RunLaplacianStudy(MPI_Comm comm);

/// Reads a comma-separated string list option into list (left unchanged when the option is absent).
PetscErrorCode ReadStringList(MPI_Comm comm, const char opt[], const char text[],
                              std::vector<std::string> *list);
/// The study's end time: -ts_max_time, else fallback [us].
PetscErrorCode StudyEndTime(MPI_Comm comm, double fallback, double *t_end);

/// (f, J f)_V / (f, f)_V for the mode f = Y_l^0 of MakeMode: the rate of f under the linearisation
/// J.
PetscErrorCode ModeRate(const SpamSurface &s, const GeometryParams &g, Mat jac, int l,
                        double *rate);
/// Interface length (1/2) sum_i V_i |grad phi|_i (phi changes by 2 across an interface) [um].
PetscErrorCode InterfaceLength(const SpamSurface &s, Vec phi, double *length);

/// -study workprecision: schemes of -wp_schemes against the reference -wp_ref on the scene's
/// problem.
PetscErrorCode RunWorkPrecisionStudy(MPI_Comm comm);
/// -study temporal: fixed-step observed orders of -tc_schemes over the steps -tc_dt.
PetscErrorCode RunTemporalStudy(MPI_Comm comm);
/// -study stiffness: SLEPc extreme eigenvalues of the Laplacian and the composition Jacobian, and
/// the explicit stability limits they predict against bisection.
PetscErrorCode RunStiffnessStudy(MPI_Comm comm);
/// Linear rate of a Laplacian eigenmode (eigenvalue lambda <= 0) about the uniform phi_u, without
/// a composition-stat: CH M* lambda (V*'' - kappa lambda), LG -Gamma* (V*'' - kappa lambda) [1/us].
double UniformStateRate(const FreeEnergyParams &fe, const CompositionParams &comp, double phi_u,
                        double lambda);
/// Rightmost eigenvalue of the continuum linearisation on a sphere of radius r at the uniform state
/// phi_u (eigenvalues q_l = l(l+1)/r^2 of -lap): CH max over l >= 1 of -M q (V'' + kappa q) (l = 0
/// is the conserved mean), LG without a composition-stat max over l >= 0 of -Gamma (V'' + kappa q).
double SphereRightmost(const FreeEnergyParams &fe, const CompositionParams &comp, double r,
                       double phi_u);
/// Rightmost eigenvalue of the Jacobian j of dynamics comp at the uniform phi_u on a vesicle of
/// radius r, by shift-and-invert from a bound of the spectrum; for CH the constant null vector ones
/// is deflated. sphere gets SphereRightmost.
PetscErrorCode JacobianRightmost(double r, const FreeEnergyParams &fe,
                                 const CompositionParams &comp, double phi_u, Mat j, Vec ones,
                                 double *right, double *right_i, double *sphere);
/// -study tstypes: every type in TSList on the scene's problem against a tight BDF reference;
/// fails unless each ends in the right answer or a refusal.
PetscErrorCode RunTsTypesStudy(MPI_Comm comm);
/// -study spatial: N-refinement of a mode's linear CH decay rate and of the scene's final state.
PetscErrorCode RunSpatialStudy(MPI_Comm comm);

} // namespace spamguv
