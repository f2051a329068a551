#include "spamguv/particles/kernel.hpp"

#include <gtest/gtest.h>

using spamguv::LucyKernel;

// Surface integral 2 pi int_0^s W(r) r dr by composite Simpson's rule on 20000 intervals.
static double SurfaceIntegral(const LucyKernel &w) {
  const int n = 20000;
  const double h = w.cutoff() / n;
  double s = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double r = k * h, f = w.W(r) * r;
    s += (k == 0 || k == n) ? f : (k % 2 ? 4 * f : 2 * f);
  }
  return 2.0 * M_PI * s * h / 3.0;
}

TEST(LucyKernel, NormalisedOnTheSurface) {
  for (double s : {0.25, 1.0, 3.0})
    EXPECT_NEAR(SurfaceIntegral(LucyKernel(s)), 1.0, 1e-6) << "sigma " << s;
}

TEST(LucyKernel, CompactAndSmooth) {
  const LucyKernel w(1.5);
  EXPECT_EQ(w.W(1.5), 0.0);
  EXPECT_EQ(w.W(2.0), 0.0);
  EXPECT_EQ(w.dWdr(1.5), 0.0);
  EXPECT_DOUBLE_EQ(w.W(0.0), 5.0 / (M_PI * 1.5 * 1.5));
  EXPECT_EQ(w.dWdr(0.0), 0.0);
}

TEST(LucyKernel, DerivativeMatchesFiniteDifference) {
  const LucyKernel w(1.0);
  for (double r : {0.05, 0.3, 0.5, 0.77, 0.95}) {
    const double h = 1e-6, fd = (w.W(r + h) - w.W(r - h)) / (2 * h);
    EXPECT_NEAR(w.dWdr(r), fd, 1e-7);
    EXPECT_NEAR(w.dWdr_over_r(r) * r, w.dWdr(r), 1e-14);
  }
}
