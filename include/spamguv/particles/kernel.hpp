// The Lucy kernel of the seed (Eq 22), normalised on the membrane surface (2-D).
#pragma once

#include <cmath>

namespace spamguv {

/// W(r) = D (1 - r/s)^3 (1 + 3 r/s) for r <= s, with D = 5 / (pi s^2) so that the surface
/// integral of W is one.
class LucyKernel {
public:
  explicit LucyKernel(double cutoff = 1.0) : s_(cutoff), d_(5.0 / (M_PI * cutoff * cutoff)) {}
  double cutoff() const { return s_; }
  /// Kernel value W(r) [1/um^2].
  double W(double r) const {
    if (r >= s_) return 0.0;
    const double q = r / s_, u = 1.0 - q;
    return d_ * u * u * u * (1.0 + 3.0 * q);
  }
  /// Radial derivative dW/dr [1/um^3]; -12 D r (1 - r/s)^2 / s^2.
  double dWdr(double r) const {
    if (r >= s_) return 0.0;
    const double u = 1.0 - r / s_;
    return -12.0 * d_ * r * u * u / (s_ * s_);
  }
  /// (dW/dr) / r, finite at r = 0 [1/um^4].
  double dWdr_over_r(double r) const {
    if (r >= s_) return 0.0;
    const double u = 1.0 - r / s_;
    return -12.0 * d_ * u * u / (s_ * s_);
  }

private:
  double s_, d_;
};

} // namespace spamguv
