// The emulator's random numbers: the Poisson sampler against its distribution, log k! against
// lgamma, and the hashed uniforms' distribution over consecutive keys.
#include "evlink/sim/emulator/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace evlink::sim::emulator {
namespace {

TEST(Random, LogFactorialMatchesLgamma) {
  for (std::uint64_t k = 0; k < 5000; k += (k < 40 ? 1 : 37)) {
    const double expect = std::lgamma(static_cast<double>(k) + 1.0);
    EXPECT_NEAR(log_factorial(k), expect, 1e-12 * std::max(1.0, expect)) << "k = " << k;
  }
}

TEST(Random, PoissonHasTheMeanAndVarianceOfItsMeanOnBothSidesOfTheMethodSwitch) {
  // GIVEN means on the multiplication branch, at the switch to PTRS and far above it
  for (double mean : {0.05, 0.7, 3.0, 9.99, 10.0, 10.5, 37.5, 2940.0, 2.5e6}) {
    SplitMix64 rng(static_cast<std::uint64_t>(mean * 1000.0) + 1);
    const int n = 40000;
    double sum = 0.0;
    double sum2 = 0.0;
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<double>(poisson(rng, mean));
      sum += k;
      sum2 += k * k;
    }
    const double m = sum / n;
    const double var = sum2 / n - m * m;
    // THEN the sample mean is within 4 standard errors and the variance within 4 of its own
    // (Var of the sample variance ≈ (μ4 − σ⁴)/n = (mean + 2 mean²)/n for a Poisson variable)
    EXPECT_NEAR(m, mean, 4.0 * std::sqrt(mean / n)) << "mean " << mean;
    EXPECT_NEAR(var, mean, 4.0 * std::sqrt((mean + 2.0 * mean * mean) / n)) << "mean " << mean;
  }
  SplitMix64 rng(3);
  EXPECT_EQ(poisson(rng, 0.0), 0U);
  EXPECT_EQ(poisson(rng, -1.0), 0U);
}

TEST(Random, PoissonFollowsItsProbabilityMassFunction) {
  // GIVEN 200,000 draws at means on either branch
  for (double mean : {4.0, 23.0, 400.0}) {
    SplitMix64 rng(77);
    const int n = 200000;
    std::vector<double> count(static_cast<std::size_t>(mean * 3 + 40), 0.0);
    for (int i = 0; i < n; ++i) {
      const std::uint64_t k = poisson(rng, mean);
      if (k < count.size()) count[k] += 1.0;
    }
    // THEN a chi-square over the cells with ≥ 20 expected draws stays below its 99.9 % point
    // (≈ dof + 3.1·√(2 dof) + 5), and the mass the sampler puts there matches the pmf
    double chi2 = 0.0;
    int dof = -1;
    for (std::size_t k = 0; k < count.size(); ++k) {
      const double kd = static_cast<double>(k);
      const double expect = n * std::exp(-mean + kd * std::log(mean) - log_factorial(k));
      if (expect < 20.0) continue;
      chi2 += (count[k] - expect) * (count[k] - expect) / expect;
      ++dof;
    }
    ASSERT_GT(dof, 5);
    EXPECT_LT(chi2, dof + 3.1 * std::sqrt(2.0 * dof) + 5.0) << "mean " << mean << ", dof " << dof;
  }
}

TEST(Random, HashedUniformsAreUniformOverConsecutiveKeys) {
  // GIVEN 100,000 draws keyed by consecutive pixel indices (as the per-pixel parameters are)
  const int n = 100000;
  std::vector<double> count(20, 0.0);
  for (int i = 0; i < n; ++i) {
    const double u = hash_uniform(9, 4, static_cast<std::uint64_t>(i), 2);
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
    count[static_cast<std::size_t>(u * 20.0)] += 1.0;
  }
  // THEN a chi-square over 20 equal cells stays below its 99.9 % point (19 dof: 43.8)
  double chi2 = 0.0;
  for (double c : count) chi2 += (c - n / 20.0) * (c - n / 20.0) / (n / 20.0);
  EXPECT_LT(chi2, 43.8);
}

}  // namespace
}  // namespace evlink::sim::emulator
