#include "spamguv/physics/initial.hpp"

#include "spamguv/core/checks.hpp"

#include <muParser.h>
#include <petscviewerhdf5.h>

namespace spamguv {

static const std::vector<std::string> kInitialNames = {"random", "noise", "expression", "file"};

PetscErrorCode InitialParams::SetFromOptions(MPI_Comm comm) {
  int t = (int)type;
  char expr[1024] = "", fname[PETSC_MAX_PATH_LEN] = "";
  PetscBool set, fset;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Initial composition", "spamguv");
  PetscCall(OptionsEnumByName(
      PetscOptionsObject, "-init_type",
      "Initial phi: random (uniform, zero mean), noise, expression or file (HDF5)", kInitialNames,
      &t, nullptr));
  PetscCall(PetscOptionsInt("-init_seed", "Seed of the random initial composition [-]", nullptr,
                            seed, &seed, nullptr));
  PetscCall(PetscOptionsReal("-init_mean", "Mean composition of the noise type [-]", nullptr, mean,
                             &mean, nullptr));
  PetscCall(PetscOptionsReal("-init_amplitude", "Noise amplitude [-]", nullptr, amplitude,
                             &amplitude, nullptr));
  PetscCall(PetscOptionsReal("-init_correlation_length",
                             "Correlation length of random phi (0: independent per particle) [um]",
                             nullptr, correlation_length, &correlation_length, nullptr));
  PetscCall(PetscOptionsString("-init_expression",
                               "phi as an expression of x, y, z [um], theta, phi [rad]", nullptr,
                               expr, expr, sizeof(expr), &set));
  PetscCall(PetscOptionsString("-init_file", "HDF5 file with the dataset phi of an earlier run",
                               nullptr, fname, fname, sizeof(fname), &fset));
  PetscOptionsEnd();
  type = (InitialType)t;
  if (set) expression = expr;
  if (fset) file = fname;
  PetscFunctionReturn(0);
}

PetscErrorCode InitialParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckRange(comm, "-init_amplitude", amplitude, 0.0, INFINITY, true, false,
                       "(dimensionless)"));
  PetscCall(CheckRange(comm, "-init_mean", mean, -INFINITY, INFINITY, false, false, "(finite)"));
  PetscCall(CheckRange(comm, "-init_correlation_length", correlation_length, 0.0, INFINITY, true,
                       false, "um (0: independent values)"));
  PetscCheck(type != InitialType::Expression || !expression.empty(), comm, PETSC_ERR_USER_INPUT,
             "-init_type expression needs -init_expression");
  PetscCheck(type != InitialType::File || !file.empty(), comm, PETSC_ERR_USER_INPUT,
             "-init_type file needs -init_file");
  PetscFunctionReturn(0);
}

RandomField::RandomField(std::uint64_t seed, double length)
    : k_(kRandomFieldModes), theta_(kRandomFieldModes) {
  for (int m = 0; m < kRandomFieldModes; ++m) {
    for (int d = 0; d < 3; ++d) { // Box-Muller, one normal deviate per (mode, component)
      const double u1 = 1.0 - Uniform01(seed, 21 + 2 * d, m), u2 = Uniform01(seed, 22 + 2 * d, m);
      k_[m][d] = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2) / length;
    }
    theta_[m] = 2.0 * M_PI * Uniform01(seed, 27, m);
  }
}

double RandomField::operator()(const Vec3 &x) const {
  double s = 0.0;
  for (int m = 0; m < kRandomFieldModes; ++m)
    s += std::cos(k_[m].dot(x) + theta_[m]);
  return std::sqrt(2.0 / kRandomFieldModes) * s;
}

PetscErrorCode SetInitialComposition(const ParticleSet &ps, const InitialParams &ip, Vec phi) {
  PetscScalar *a;
  PetscFunctionBeginUser;
  PetscCall(ip.Check(ps.comm()));
  PetscCall(VecGetArray(phi, &a));
  switch (ip.type) {
  case InitialType::Random:
  case InitialType::Noise: {
    const double mean = ip.type == InitialType::Random ? 0.0 : ip.mean,
                 amp = ip.type == InitialType::Random ? 1.0 : ip.amplitude;
    if (ip.correlation_length > 0) {
      const RandomField f(ip.seed, ip.correlation_length);
      for (PetscInt i = 0; i < ps.owned(); ++i)
        a[i] = mean + amp / std::sqrt(3.0) * f(ps.pos()[i]);
    } else
      for (PetscInt i = 0; i < ps.owned(); ++i)
        a[i] = mean + amp * (2.0 * Uniform01(ip.seed, 20, ps.site(i)) - 1.0);
    break;
  }
  case InitialType::Expression: {
    double x, y, z, th, az;
    mu::Parser parser;
    int ok = 1;
    std::string msg;
    try {
      parser.DefineVar("x", &x);
      parser.DefineVar("y", &y);
      parser.DefineVar("z", &z);
      parser.DefineVar("theta", &th);
      parser.DefineVar("phi", &az);
      parser.DefineConst("pi", M_PI);
      parser.SetExpr(ip.expression);
      x = y = z = th = az = 0.0;
      parser.Eval();
      for (PetscInt i = 0; i < ps.owned(); ++i) {
        const Vec3 &p = ps.pos()[i];
        x = p.x();
        y = p.y();
        z = p.z();
        th = std::acos(std::max(-1.0, std::min(1.0, p.norm() > 0 ? z / p.norm() : 1.0)));
        az = std::atan2(y, x);
        a[i] = parser.Eval();
      }
    } catch (mu::Parser::exception_type &e) {
      ok = 0;
      msg = e.GetMsg();
    }
    PetscCall(VecRestoreArray(phi, &a));
    int all;
    PetscCallMPI(MPIU_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, ps.comm()));
    PetscCheck(all, ps.comm(), PETSC_ERR_USER_INPUT,
               "Option -init_expression '%s' does not parse: %s (variables: x, y, z, theta, phi)",
               ip.expression.c_str(), msg.empty() ? "error on another rank" : msg.c_str());
    PetscCall(VecGetArray(phi, &a));
    break;
  }
  case InitialType::File: {
    PetscCall(VecRestoreArray(phi, &a));
    PetscBool exists;
    PetscCall(PetscTestFile(ip.file.c_str(), 'r', &exists));
    PetscCheck(exists, ps.comm(), PETSC_ERR_FILE_OPEN, "Option -init_file: cannot read %s",
               ip.file.c_str());
    PetscViewer v;
    PetscCall(PetscViewerHDF5Open(ps.comm(), ip.file.c_str(), FILE_MODE_READ, &v));
    PetscCall(PetscObjectSetName((PetscObject)phi, "phi"));
    PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
    const PetscErrorCode ierr = VecLoad(phi, v);
    PetscPopErrorHandler();
    PetscCall(PetscViewerDestroy(&v));
    PetscCheck(!ierr, ps.comm(), PETSC_ERR_FILE_UNEXPECTED,
               "Option -init_file %s: no dataset 'phi' with %" PetscInt_FMT
               " values (a file from -phi_final_view hdf5:FILE of a run with the same N)",
               ip.file.c_str(), ps.size());
    PetscReal norm;
    PetscCall(VecNorm(phi, NORM_INFINITY, &norm));
    PetscCheck(
        !PetscIsInfOrNanReal(norm), ps.comm(), PETSC_ERR_FILE_UNEXPECTED,
        "Option -init_file %s: the dataset 'phi' has values that are not finite (Inf or NaN)",
        ip.file.c_str());
    PetscCall(VecGetArray(phi, &a));
    break;
  }
  default:
    SETERRQ(ps.comm(), PETSC_ERR_SUP, "Unknown initial type");
  }
  PetscCall(VecRestoreArray(phi, &a));
  if (ip.type == InitialType::Random) { // the seed's zero total composition, exactly
    PetscScalar s;
    PetscCall(VecSum(phi, &s));
    PetscCall(VecShift(phi, -s / ps.size()));
  }
  PetscFunctionReturn(0);
}

} // namespace spamguv
