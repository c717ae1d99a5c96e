// The pixel model on its own: rates, closed form against an independent ODE solver, the ESIM
// reconstruction invariant, refractory spacing, free (closed-form) vs stepped evolution.
#include "evlink/sim/emulator/pixel_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "emulator_testing.hpp"

namespace evlink::sim::emulator {
namespace {

constexpr Geometry kSmall{8, 8};

TEST(PixelModel, MeanRateIsTheTimeAverageOfTheClampedRate) {
  // GIVEN the evk4 photoreceptor (clamped at 1 Hz and 12 kHz)
  const PixelModel m(EmulatorConfig::evk4(), kSmall);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> lj(std::log(0.5), std::log(1e5));
  for (int trial = 0; trial < 1000; ++trial) {
    const double j0 = std::exp(lj(rng));
    const double j1 = std::exp(lj(rng));
    // WHEN averaging k(J) numerically over J linear in t
    double sum = 0.0;
    constexpr int kN = 4000;
    for (int i = 0; i < kN; ++i) {
      const double j = j0 + (j1 - j0) * (i + 0.5) / kN;
      sum += m.rate(j - m.config().dark_lux);
    }
    // THEN the closed form agrees
    EXPECT_NEAR(m.mean_rate(j0, j1), sum / kN, 1e-6 * m.rate(1e9)) << j0 << " " << j1;
  }
}

TEST(PixelModel, CutoffRisesWithIrradianceAndIsClamped) {
  const PixelModel m(EmulatorConfig::evk4(), kSmall);
  EXPECT_NEAR(m.cutoff_hz(999.0), 4000.0, 1e-9);  // f_ref at J = I_ref
  EXPECT_LT(m.cutoff_hz(100.0), m.cutoff_hz(500.0));
  EXPECT_DOUBLE_EQ(m.cutoff_hz(1e7), 12000.0);
  EXPECT_DOUBLE_EQ(m.cutoff_hz(0.0), 200.0);   // the low-light floor (4 kHz · I_dark / I_ref = 4 Hz below it)
  EXPECT_DOUBLE_EQ(m.cutoff_hz(10.0), 200.0);  // 44 Hz by the linear law
  EmulatorConfig linear = EmulatorConfig::evk4();
  linear.pixel.cutoff_min_hz = 1.0;
  EXPECT_DOUBLE_EQ(PixelModel(linear, kSmall).cutoff_hz(0.0), 4.0);
}

TEST(PixelModel, ThresholdsAreFrozenSeededAndSpread) {
  EmulatorConfig c = EmulatorConfig::evk4();
  const PixelModel a(c, kEvk4Geometry);
  const PixelModel b(c, kEvk4Geometry);
  c.pixel.seed = 2;
  const PixelModel other(c, kEvk4Geometry);
  double sum = 0.0;
  double sum2 = 0.0;
  constexpr int kN = 20000;
  int differ = 0;
  for (std::uint32_t i = 0; i < kN; ++i) {
    EXPECT_EQ(a.threshold_on(i), b.threshold_on(i));
    differ += a.threshold_on(i) != other.threshold_on(i);
    sum += a.threshold_off(i);
    sum2 += a.threshold_off(i) * a.threshold_off(i);
  }
  EXPECT_GT(differ, kN * 9 / 10);
  const double mean = sum / kN;
  const double sd = std::sqrt(sum2 / kN - mean * mean);
  EXPECT_NEAR(mean, 0.22, 4 * 0.02 / std::sqrt(kN));
  EXPECT_NEAR(sd, 0.02, 0.001);
}

// Drives one pixel with a random piecewise-linear irradiance (large and small steps, ramps and
// holds) and returns its events; `checks` gets (t, V, V_ref) after every step.
struct Trace {
  double t, v, v_ref;
  std::size_t events;  // emitted so far
};

std::vector<RawEvent> drive_random(const PixelModel& m, PixelState& s, std::uint64_t seed, int steps,
                                   std::vector<Trace>* checks, std::vector<double>* lux_at = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> llux(std::log(1.0), std::log(20000.0));
  std::uniform_real_distribution<double> dur(0.5, 400.0);
  std::vector<RawEvent> out;
  double lux = 50.0;
  m.init(s, 3, lux, 0.0);
  for (int i = 0; i < steps; ++i) {
    const double next = (i % 3 == 0) ? lux : std::exp(llux(rng));
    const double t1 = s.t + dur(rng);
    m.step(s, 3, t1, lux, next, out);
    lux = next;
    if (checks) checks->push_back(Trace{s.t, s.v, s.v_ref, out.size()});
    if (lux_at) lux_at->push_back(lux);
  }
  return out;
}

TEST(PixelModel, EventsTimesThresholdReconstructTheLowPassedLogIntensity) {
  // GIVEN the low-pass pixel without refractory period or latency (ESIM's invariant setting)
  const EmulatorConfig c = testing::ideal_lowpass_config();
  const PixelModel m(c, kSmall);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    PixelState s;
    std::vector<Trace> checks;
    const std::vector<RawEvent> events = drive_random(m, s, seed, 200, &checks);
    ASSERT_FALSE(events.empty());
    // WHEN summing ±θ of the events up to each check time
    const double th_on = m.threshold_on(3);
    const double th_off = m.threshold_off(3);
    double recon = std::log(50.0 + c.pixel.dark_lux);
    std::size_t e = 0;
    for (const Trace& tr : checks) {
      for (; e < tr.events; ++e) recon += events[e].p ? th_on : -th_off;
      // THEN V stays within one threshold of the reconstruction, which is V_ref
      EXPECT_LT(tr.v - recon, th_on + 1e-9) << "seed " << seed << " t " << tr.t;
      EXPECT_GT(tr.v - recon, -th_off - 1e-9) << "seed " << seed << " t " << tr.t;
      EXPECT_NEAR(tr.v_ref, recon, 1e-6);
    }
  }
}

TEST(PixelModel, ClosedFormMatchesAnIndependentOdeSolver) {
  // GIVEN a pixel driven by ramps and holds, and RK4 on the same ODE with I linear per step
  const EmulatorConfig c = testing::ideal_lowpass_config();
  const PixelModel m(c, kSmall);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> llux(std::log(2.0), std::log(5000.0));
  std::uniform_real_distribution<double> dur(1.0, 300.0);
  PixelState s;
  m.init(s, 0, 30.0, 0.0);
  std::vector<RawEvent> out;
  double v_ref_ode = s.v;
  double lux = 30.0;
  double max_err = 0.0;
  for (int i = 0; i < 300; ++i) {
    const double next = std::exp(llux(rng));
    const double h = dur(rng);
    // reference
    auto f = [&](double tau, double v) {
      const double l = lux + (next - lux) * tau / h;
      return m.rate(l) * (m.log_intensity(l) - v);
    };
    const int n = static_cast<int>(std::ceil(h / 0.05));
    const double dt = h / n;
    for (int q = 0; q < n; ++q) {
      const double tau = q * dt;
      const double k1 = f(tau, v_ref_ode);
      const double k2 = f(tau + 0.5 * dt, v_ref_ode + 0.5 * dt * k1);
      const double k3 = f(tau + 0.5 * dt, v_ref_ode + 0.5 * dt * k2);
      const double k4 = f(tau + dt, v_ref_ode + dt * k3);
      v_ref_ode += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    m.step(s, 0, s.t + h, lux, next, out);
    lux = next;
    max_err = std::max(max_err, std::abs(s.v - v_ref_ode));
  }
  // THEN the piecewise closed form (pieces of ≤ max_log_step) stays close: ≈ max_log_step²/8
  EXPECT_LT(max_err, 0.02);
}

TEST(PixelModel, DimPixelStepMatchesTheClosedFormInExtendedPrecision) {
  // GIVEN dim pixels (k·h ≪ 0.03, where 1 − e^{−kh} is taken from its Taylor series) and brighter
  // ones (the exp branch), one piece per step (|Δu| ≤ max_log_step), no crossing (high thresholds)
  EmulatorConfig c = EmulatorConfig::evk4();
  c.pixel.threshold_on = 5.0;
  c.pixel.threshold_off = 5.0;
  c.pixel.threshold_sigma = 0.0;
  const PixelModel m(c, kSmall);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> llux(std::log(0.01), std::log(3000.0));
  std::uniform_real_distribution<double> ldur(std::log(0.01), std::log(400.0));
  std::uniform_real_distribution<double> dv(-0.2, 0.2);
  std::vector<RawEvent> out;
  double max_excess = 0.0;
  for (int trial = 0; trial < 20000; ++trial) {
    const double i0 = std::exp(llux(rng));
    const double i1 = i0 * std::exp(dv(rng));
    const double h = std::exp(ldur(rng));
    PixelState s;
    m.init(s, 0, i0, 0.0);
    s.v += dv(rng);  // not settled
    const long double v0 = s.v;
    // WHEN stepping, and evaluating V(h) = V0 + (u0 − V0)E + s(kh − E)/k with E = −expm1(−kh) in long double
    m.step(s, 0, h, i0, i1, out);
    const long double u0 = std::log(static_cast<long double>(i0) + c.pixel.dark_lux);
    const long double u1 = std::log(static_cast<long double>(i1) + c.pixel.dark_lux);
    const long double k = m.mean_rate(i0 + c.pixel.dark_lux, i1 + c.pixel.dark_lux);
    const long double kh = k * h;
    const long double e = -std::expm1(-kh);
    const long double slope = (u1 - u0) / h;
    const long double v_ref = v0 + (u0 - v0) * e + slope * (kh - e) / k;
    // THEN the double result agrees to 1e-9 of the change of V plus a few ulps of V (the series
    // is exact to < 1/2 ulp; the rest is the rounding of u0, u1 and of the sums in double)
    const long double change = std::abs(v_ref - v0);
    const long double excess = std::abs(static_cast<long double>(s.v) - v_ref) - 1e-9L * change;
    max_excess = std::max(max_excess, static_cast<double>(excess));
  }
  EXPECT_TRUE(out.empty());
  EXPECT_LT(max_excess, 1e-13);
}

TEST(PixelModel, StepWithGivenLogarithmsIsStepBitForBit) {
  // GIVEN two copies of a pixel on random drives
  const PixelModel m(EmulatorConfig::evk4(), kSmall);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> llux(std::log(0.1), std::log(5000.0));
  PixelState a;
  m.init(a, 3, 40.0, 0.0);
  PixelState b = a;
  std::vector<RawEvent> ea;
  std::vector<RawEvent> eb;
  double lux = 40.0;
  for (int i = 0; i < 2000; ++i) {
    const double next = static_cast<double>(static_cast<float>(std::exp(llux(rng))));
    const double t1 = a.t + 1.0 + static_cast<double>(i % 7) * 13.0;
    // WHEN one takes step() and the other step_with_log() with the logarithms computed outside
    m.step(a, 3, t1, lux, next, ea);
    m.step_with_log(b, 3, t1, lux, next, m.log_intensity(lux), m.log_intensity(next), eb);
    lux = next;
  }
  // THEN states and events are identical
  ASSERT_GT(ea.size(), 100U);
  ASSERT_EQ(ea.size(), eb.size());
  for (std::size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].t, eb[i].t);
    EXPECT_EQ(ea[i].p, eb[i].p);
  }
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.v_ref, b.v_ref);
  EXPECT_EQ(a.events, b.events);
  // and the state is one cache line
  EXPECT_EQ(sizeof(PixelState), 64U);
  EXPECT_EQ(alignof(PixelState), 64U);
}

TEST(PixelModel, RefractoryAndLatencyKeepEventsApart) {
  EmulatorConfig c = testing::ideal_lowpass_config();
  c.pixel.refractory_us = 25.0;
  c.pixel.latency_us = 15.0;
  c.pixel.jitter_us = 10.0;
  const PixelModel m(c, kSmall);
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    PixelState s;
    const std::vector<RawEvent> ev = drive_random(m, s, seed, 300, nullptr);
    ASSERT_GT(ev.size(), 10U);
    for (std::size_t i = 1; i < ev.size(); ++i) EXPECT_GE(ev[i].t - ev[i - 1].t, 25) << seed;
  }
}

TEST(PixelModel, StepEdgeOfContrastCGivesFloorCOverThetaEvents) {
  const EmulatorConfig c = testing::ideal_lowpass_config();
  const PixelModel m(c, kSmall);
  for (double contrast : {0.15, 0.5, 1.37, 3.0, 6.2}) {
    PixelState s;
    m.init(s, 5, 100.0, 0.0);
    std::vector<RawEvent> out;
    const double bright = (100.0 + c.pixel.dark_lux) * std::exp(contrast) - c.pixel.dark_lux;
    m.step(s, 5, 10.0, 100.0, 100.0, out);
    m.step(s, 5, 20000.0, bright, bright, out);  // instant edge at t = 10 µs, then hold
    const double theta = m.threshold_on(5);
    EXPECT_EQ(out.size(), static_cast<std::size_t>(std::floor(contrast / theta))) << contrast;
    for (const RawEvent& e : out) EXPECT_EQ(e.p, 1);
  }
}

TEST(PixelModel, FreeEvolutionEqualsSteppingAConstantInput) {
  // GIVEN two copies of a pixel left far from its background by a bright flash
  EmulatorConfig c = testing::ideal_lowpass_config();
  c.pixel.refractory_us = 7.0;
  c.pixel.latency_us = 3.0;
  const PixelModel m(c, kSmall);
  PixelState a;
  m.init(a, 2, 20.0, 0.0);
  std::vector<RawEvent> ea;
  m.step(a, 2, 300.0, 20.0, 5000.0, ea);
  m.step(a, 2, 400.0, 5000.0, 5000.0, ea);
  PixelState b = a;
  std::vector<RawEvent> eb = ea;
  // WHEN one relaxes in closed form and the other is stepped with the background as input
  m.advance_free(a, 2, 20000.0, ea);
  for (double t = 400.0; t < 20000.0;) {
    t = std::min(20000.0, t + 37.0);
    m.step(b, 2, t, 20.0, 20.0, eb);
  }
  // THEN both emit the same events and end in the same state
  ASSERT_EQ(ea.size(), eb.size());
  for (std::size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].p, eb[i].p);
    EXPECT_NEAR(static_cast<double>(ea[i].t), static_cast<double>(eb[i].t), 1.0);
  }
  EXPECT_NEAR(a.v, b.v, 1e-9);
  EXPECT_NEAR(a.v_ref, b.v_ref, 1e-6);
  EXPECT_GT(ea.size(), 20U);
}

TEST(PixelModel, NoiseOnABlindPixelIsLost) {
  EmulatorConfig c = testing::ideal_lowpass_config();
  c.pixel.refractory_us = 50.0;
  const PixelModel m(c, kSmall);
  PixelState s;
  m.init(s, 1, 20.0, 0.0);
  std::vector<RawEvent> out;
  EXPECT_TRUE(m.noise(s, 1, EventKind::kShot, true, true, 0, out));
  m.advance_free(s, 1, 30.0, out);
  EXPECT_FALSE(m.noise(s, 1, EventKind::kLeak, true, true, 0, out));
  m.advance_free(s, 1, 60.0, out);
  EXPECT_TRUE(m.noise(s, 1, EventKind::kLeak, true, true, 0, out));
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[0].kind, EventKind::kShot);
  EXPECT_EQ(out[1].t, 60);
}

TEST(PixelModel, CleanPixelFollowsJumpsWithBursts) {
  // With the low-pass off and no blind time, a jump of u by C gives floor(C/θ) events at once.
  const EmulatorConfig c = EmulatorConfig::clean();
  const PixelModel m(c, kSmall);
  PixelState s;
  m.init(s, 0, 10.0, 0.0);
  std::vector<RawEvent> out;
  m.step(s, 0, 5.0, 10.0, 10.0, out);
  m.step(s, 0, 6.0, (11.0 * std::exp(1.01)) - 1.0, (11.0 * std::exp(1.01)) - 1.0, out);
  ASSERT_EQ(out.size(), 5U);
  for (const RawEvent& e : out) EXPECT_EQ(e.t, 5);
}

}  // namespace
}  // namespace evlink::sim::emulator
