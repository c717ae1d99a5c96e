#include "evlink/estimator/ga_ukf.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "evlink/core/error.hpp"
#include "testing/blob_generator.hpp"

namespace evlink::estimator {
namespace {

using evlink::testing::BlobPath;
using evlink::testing::BlobSpec;
using evlink::testing::BlobStream;
using evlink::testing::BlobTruth;
using evlink::testing::blob_truth;
using evlink::testing::generate_blob_events;
using evlink::testing::score_track;
using evlink::testing::split_packets;
using evlink::testing::TrackScore;

constexpr TimeUs kPacketUs = 4000;

// ---------------------------------------------------------------------------------------------
// UnscentedCore against a linear Kalman filter.

template <int N>
Eigen::Matrix<double, N, N> random_spd(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix<double, N, N> a;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) a(i, j) = g(rng);
  const Eigen::Matrix<double, N, N> spd = scale * (a * a.transpose() / N + 0.1 * Eigen::Matrix<double, N, N>::Identity());
  return spd;
}

template <int N, int M>
void check_linear_equivalence(std::uint64_t seed, int trials, const SigmaPointConfig& sp) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const UnscentedCore<N, M> core(sp);
  const RnS1Manifold<N> space;
  const RnS1Manifold<M> mspace;
  using State = Eigen::Matrix<double, N, 1>;
  using Meas = Eigen::Matrix<double, M, 1>;
  for (int trial = 0; trial < trials; ++trial) {
    Eigen::Matrix<double, N, N> F;
    Eigen::Matrix<double, M, N> H;
    State x;
    Meas z;
    for (int i = 0; i < N; ++i) {
      x(i) = g(rng);
      for (int j = 0; j < N; ++j) F(i, j) = (i == j ? 1.0 : 0.0) + 0.3 * g(rng);
    }
    for (int i = 0; i < M; ++i) {
      z(i) = g(rng);
      for (int j = 0; j < N; ++j) H(i, j) = g(rng);
    }
    Eigen::Matrix<double, N, N> P = random_spd<N>(rng, 1.0);
    const Eigen::Matrix<double, N, N> Q = random_spd<N>(rng, 0.1);
    const Eigen::Matrix<double, M, M> R = random_spd<M>(rng, 0.5);

    // Closed-form Kalman filter.
    const State x_kf_pred = F * x;
    const Eigen::Matrix<double, N, N> P_kf_pred = F * P * F.transpose() + Q;
    const Eigen::Matrix<double, M, M> S = H * P_kf_pred * H.transpose() + R;
    const Eigen::Matrix<double, N, M> K = (S.ldlt().solve(H * P_kf_pred)).transpose();
    const State x_kf = x_kf_pred + K * (z - H * x_kf_pred);
    const Eigen::Matrix<double, N, N> P_kf = P_kf_pred - K * S * K.transpose();

    // Unscented filter.
    State xu = x;
    const auto f = [&F](const State& s) -> State { return F * s; };
    const auto h = [&H](const State& s) -> Meas { return H * s; };
    ASSERT_TRUE(core.predict(space, f, Q, xu, P));
    EXPECT_LT((xu - x_kf_pred).norm(), 1e-9 * (1.0 + x_kf_pred.norm()));
    EXPECT_LT((P - P_kf_pred).norm(), 1e-9 * (1.0 + P_kf_pred.norm()));
    typename UnscentedCore<N, M>::MeasurementPrediction pred;
    ASSERT_TRUE(core.predict_measurement(space, mspace, h, xu, P, R, pred));
    EXPECT_LT((pred.S - S).norm(), 1e-9 * (1.0 + S.norm()));
    const Meas nu = mspace.minus(z, pred.z_hat);
    UnscentedCore<N, M>::correct(space, pred, nu, xu, P);
    EXPECT_LT((xu - x_kf).norm(), 1e-9 * (1.0 + x_kf.norm()));
    EXPECT_LT((P - P_kf).norm(), 1e-9 * (1.0 + P_kf.norm()));
  }
}

TEST(GaUkfCore, EqualsLinearKalmanFilterSmall) {
  check_linear_equivalence<4, 2>(1, 1000, SigmaPointConfig{});
  check_linear_equivalence<4, 2>(2, 300, SigmaPointConfig{1.0, 0.0, 1.0});
}

TEST(GaUkfCore, EqualsLinearKalmanFilterBlobSized) {
  check_linear_equivalence<kBlobStateDim, kBlobMeasurementDim>(3, 300, SigmaPointConfig{});
}

TEST(GaUkfCore, WeightsSumToOne) {
  const BlobUnscentedCore core;
  EXPECT_NEAR(core.mean_weights().sum(), 1.0, 1e-12);
  EXPECT_LT(core.mean_weights()(0), 0.0);  // α = 0.5: negative central weight, handled by the mean
  EXPECT_NEAR(core.gamma(), std::sqrt(2.0), 1e-12);
}

TEST(GaUkfCore, NonPositiveDefiniteCovarianceFailsCleanly) {
  const UnscentedCore<2, 1> core;
  const RnS1Manifold<2> space;
  Eigen::Vector2d x(1.0, 2.0);
  Eigen::Matrix2d P;
  P << 1.0, 2.0, 2.0, 1.0;  // indefinite
  const auto f = [](const Eigen::Vector2d& s) -> Eigen::Vector2d { return s; };
  EXPECT_FALSE(core.predict(space, f, Eigen::Matrix2d::Zero(), x, P));
  EXPECT_DOUBLE_EQ(x(0), 1.0);
}

// A (θ, ω) filter measuring θ while θ runs through ±π. On S^1 it follows; the same filter with
// plain vector arithmetic sees a 2π innovation at the wrap and swings the long way round.
template <class Space, class MSpace>
double max_tracking_error_through_wrap(const Space& space, const MSpace& mspace) {
  const UnscentedCore<2, 1> core;
  Eigen::Vector2d x(2.9, 3.0);  // θ (rad), ω (rad/s)
  Eigen::Matrix2d P = Eigen::Vector2d(0.01, 0.1).asDiagonal();
  const double dt = 0.01;
  const auto f = [dt, &space](const Eigen::Vector2d& s) -> Eigen::Vector2d {
    return space.plus(s, Eigen::Vector2d(s(1) * dt, 0.0));
  };
  const auto h = [](const Eigen::Vector2d& s) -> Eigen::Matrix<double, 1, 1> {
    return Eigen::Matrix<double, 1, 1>(s(0));
  };
  Eigen::Matrix2d Q;
  Q << 1e-6, 0.0, 0.0, 1e-4;
  const Eigen::Matrix<double, 1, 1> R(1e-4);
  double worst = 0.0;
  for (int k = 1; k <= 100; ++k) {
    EXPECT_TRUE(core.predict(space, f, Q, x, P));
    const double truth = 2.9 + 3.0 * dt * k;
    const Eigen::Matrix<double, 1, 1> z(wrap_angle(truth));  // the sensor reports [−π, π)
    typename UnscentedCore<2, 1>::MeasurementPrediction pred;
    EXPECT_TRUE(core.predict_measurement(space, mspace, h, x, P, R, pred));
    const Eigen::Matrix<double, 1, 1> nu = mspace.minus(z, pred.z_hat);
    UnscentedCore<2, 1>::correct(space, pred, nu, x, P);
    worst = std::max(worst, std::abs(wrap_angle(x(0) - truth)));
  }
  return worst;
}

TEST(GaUkfCore, OrientationThroughTheWrapFollowsTheShortWay) {
  const double on_circle =
      max_tracking_error_through_wrap(RnS1Manifold<2>(0, kTwoPi), RnS1Manifold<1>(0, kTwoPi));
  const double euclidean = max_tracking_error_through_wrap(RnS1Manifold<2>(), RnS1Manifold<1>());
  EXPECT_LT(on_circle, 0.05);
  EXPECT_GT(euclidean, 1.0);
}

// ---------------------------------------------------------------------------------------------
// The tracker on synthetic blinking blobs.

BlobEstimate initial_from(const BlobSpec& spec) {
  // What acquisition gives: centre and size, no velocity, orientation unknown.
  const BlobTruth g = blob_truth(spec, spec.t0);
  BlobEstimate e;
  e.t = spec.t0;
  e.x = g.x + 1.0;
  e.y = g.y - 1.0;
  e.semi_major = e.semi_minor = 0.5 * (g.semi_major + g.semi_minor) * 1.3;
  e.valid = true;
  return e;
}

BlobSpec moving_spec(BlobPath path, double speed, std::uint64_t seed) {
  BlobSpec s;
  s.seed = seed;
  s.path = path;
  s.speed_px_per_s = speed;
  s.x0 = 150.0;
  s.y0 = 150.0;
  s.heading_rad = 0.45;
  s.duration_us = path == BlobPath::kLine ? std::min<TimeUs>(300'000, static_cast<TimeUs>(1.0e6 * 900.0 / speed))
                                          : 300'000;
  return s;
}

struct TrackCase {
  BlobPath path;
  double speed;
  double rmse_bound_px;
};

class GaUkfTracking : public ::testing::TestWithParam<TrackCase> {};

TEST_P(GaUkfTracking, MovingBlinkingBlobIsTracked) {
  const TrackCase c = GetParam();
  const BlobSpec spec = moving_spec(c.path, c.speed, 17);
  const BlobStream stream = generate_blob_events(spec);
  GaUkf ukf;
  ukf.reset(initial_from(spec));
  const TrackScore score = score_track(ukf, spec, stream.events, kPacketUs, 10);
  std::printf("[ metric ] gaukf %s %5.0f px/s: rmse %.3f px, max %.3f px, axis rmse %.3f px, gated %llu/%llu\n",
              c.path == BlobPath::kLine ? "line  " : "circle", c.speed, score.rmse_px, score.max_error_px,
              score.axis_rmse_px, static_cast<unsigned long long>(ukf.stats().gated),
              static_cast<unsigned long long>(ukf.stats().packets));
  EXPECT_TRUE(score.all_finite);
  EXPECT_FALSE(score.lost);
  EXPECT_GT(score.scored, 10u);
  EXPECT_LT(score.rmse_px, c.rmse_bound_px);
}

// Bounds: about 1.5× the RMSE measured with these seeds (0.3 px on lines; 0.8 px on the
// 10 000 px/s circle, where the centripetal acceleration of 3.3e5 px/s² bends the packet's arc).
INSTANTIATE_TEST_SUITE_P(Speeds, GaUkfTracking,
                         ::testing::Values(TrackCase{BlobPath::kLine, 1000.0, 0.5}, TrackCase{BlobPath::kLine, 5000.0, 0.5},
                                           TrackCase{BlobPath::kLine, 10000.0, 0.5},
                                           TrackCase{BlobPath::kCircle, 1000.0, 0.5},
                                           TrackCase{BlobPath::kCircle, 5000.0, 0.6},
                                           TrackCase{BlobPath::kCircle, 10000.0, 1.2}));

TEST(GaUkfTrackingNrz, RandomBitsWithEmptyPacketsKeepTheTrack) {
  // GIVEN 1 kb/s random NRZ data: runs of 4+ equal bits leave whole 4 ms packets without events
  BlobSpec spec = moving_spec(BlobPath::kLine, 3000.0, 23);
  spec.bit_rate_hz = 1000.0;
  std::mt19937_64 rng(5);
  for (int i = 0; i < 64; ++i) spec.bits.push_back(static_cast<int>(rng() & 1u));
  spec.bits.insert(spec.bits.end(), {1, 1, 1, 1, 1, 1, 1, 1, 1, 1});
  const BlobStream stream = generate_blob_events(spec);
  GaUkf ukf;
  ukf.reset(initial_from(spec));
  const TrackScore score = score_track(ukf, spec, stream.events, kPacketUs, 10);
  std::printf("[ metric ] gaukf nrz 1 kb/s 3000 px/s: rmse %.3f px, sparse packets %llu\n", score.rmse_px,
              static_cast<unsigned long long>(ukf.stats().sparse));
  EXPECT_GT(ukf.stats().sparse, 0u);
  EXPECT_FALSE(score.lost);
  EXPECT_LT(score.rmse_px, 2.0);
}

TEST(GaUkfSupport, BackgroundInALongDarkRunDoesNotPullTheTrack) {
  // GIVEN a 1 kbit/s LED at 5000 px/s blinking for 11 ms, then dark for 9 ms (two whole packets), and
  // in them eight background ON events per packet just behind the LED (what the gate, widened by
  // coasting, catches on an emulated EVK4: noise and stragglers of the pixels just left)
  BlobSpec spec = moving_spec(BlobPath::kLine, 5000.0, 29);
  spec.bit_rate_hz = 1000.0;
  spec.bits = {1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  spec.noise_rate_hz = 0.0;
  BlobStream stream = generate_blob_events(spec);
  add_dark_run_background(spec, stream, 2000.0, 8.0, 2.0, 31);
  // WHEN the pipeline's GA-UKF (centre on ON events) tracks it, with and without the support test
  double rmse[2];
  for (int with_rule = 0; with_rule < 2; ++with_rule) {
    GaUkf::Config cfg;
    cfg.measurement.off_event_weight = 0.0;  // as in the pipeline
    if (with_rule == 0) cfg.min_support_fraction = 0.0;
    GaUkf ukf(cfg);
    ukf.reset(initial_from(spec));
    const TrackScore score = score_track(ukf, spec, stream.events, kPacketUs, 10);
    EXPECT_FALSE(score.lost);
    rmse[with_rule] = score.rmse_px;
    std::printf("[ metric ] gaukf dark runs with background, min_support_fraction %s: rmse %.3f px, max %.3f px, "
                "sparse %llu/%llu\n",
                with_rule ? "0.1" : "0  ", score.rmse_px, score.max_error_px,
                static_cast<unsigned long long>(ukf.stats().sparse), static_cast<unsigned long long>(ukf.stats().packets));
  }
  // THEN the track coasts through the dark packets instead of following the background behind it
  // (measured: 1.4 px with the rule, 4.1 px without, 0.8 px with no background at all)
  EXPECT_LT(rmse[1], 2.0);
  EXPECT_GT(rmse[0], 2.0 * rmse[1]);  // the case the test is for: without the rule it is pulled back
}

// ---------------------------------------------------------------------------------------------
// Degenerate packets.

void expect_sane(const BlobEstimate& e) {
  EXPECT_TRUE(std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.vx) && std::isfinite(e.vy));
  EXPECT_TRUE(std::isfinite(e.theta) && std::isfinite(e.position_std));
  EXPECT_GT(e.semi_minor, 0.0);
  EXPECT_GE(e.semi_major, e.semi_minor);
  EXPECT_TRUE(e.valid);
}

TEST(GaUkfDegenerate, EmptyOneEventAndOnePixelPacketsStayFinite) {
  GaUkf ukf;
  BlobEstimate init;
  init.t = 0;
  init.x = 100;
  init.y = 100;
  init.semi_major = init.semi_minor = 3;
  ukf.reset(init);
  ukf.accept({}, 4000);
  expect_sane(ukf.estimate());
  const std::vector<Event> one{make_event(5000, 101, 99, 1)};
  ukf.accept(one, 8000);
  expect_sane(ukf.estimate());
  std::vector<Event> pixel;
  for (int i = 0; i < 2000; ++i) pixel.push_back(make_event(8000 + i, 100, 100, i % 2));
  for (int k = 0; k < 50; ++k) {
    std::vector<Event> shifted = pixel;
    for (Event& e : shifted) e.t += 4000 * k;
    ukf.accept(shifted, 12'000 + 4000 * k);
    expect_sane(ukf.estimate());
  }
  // Many one-pixel packets shrink the blob towards the 0.5 px floor, never to 0.
  EXPECT_GT(ukf.estimate().semi_minor, 0.3);
  EXPECT_LT(ukf.estimate().semi_major, 1.0);
  EXPECT_EQ(ukf.stats().sparse, 2u);
  EXPECT_FALSE(ukf.lost());
}

TEST(GaUkfDegenerate, AMillionEventsInOnePacket) {
  BlobSpec spec;
  spec.speed_px_per_s = 0.0;
  spec.x0 = 640;
  spec.y0 = 360;
  spec.duration_us = 4000;
  spec.bit_rate_hz = 250'000.0;   // 1000 edges in 4 ms
  spec.events_per_edge = 1000.0;  // → ~10^6 events
  spec.edge_latency_us = 1.0;
  const BlobStream stream = generate_blob_events(spec);
  ASSERT_GT(stream.events.size(), 900'000u);
  GaUkf ukf;
  ukf.reset(initial_from(spec));
  ukf.accept(stream.events, 3999);
  const BlobEstimate e = ukf.estimate();
  expect_sane(e);
  // THEN the measurement is exact and the estimate moves towards it (one packet cannot separate
  // position from the still unknown velocity)
  EXPECT_NEAR(ukf.last_measurement().centre_px.x(), 640.0, 0.05);
  EXPECT_NEAR(ukf.last_measurement().centre_px.y(), 360.0, 0.05);
  EXPECT_LT(std::hypot(e.x - 640.0, e.y - 360.0), std::hypot(1.0, 1.0));
  EXPECT_EQ(ukf.stats().updates, 1u);
}

// ---------------------------------------------------------------------------------------------
// Orientation handling.

struct OrientationRun {
  double max_axial_error = 0;   // max |θ̂ − θ| modulo π of the estimate's major axis (rad)
  double rms_axial_error = 0;   // RMS of the same (rad)
  double max_step = 0;          // largest change of the state's θ between packets, modulo π (rad)
  std::uint64_t gated = 0;
  bool lost = false;
};

OrientationRun run_orientation(const BlobSpec& spec, const GaUkf::Config& cfg) {
  const BlobStream stream = generate_blob_events(spec);
  GaUkf ukf(cfg);
  BlobEstimate init = initial_from(spec);
  init.semi_major = spec.sigma_major_px;
  init.semi_minor = spec.sigma_minor_px;
  init.theta = spec.theta0_rad;
  ukf.reset(init);
  OrientationRun out;
  double prev = ukf.state()(kStateTheta);
  double sum_sq = 0.0;
  int k = 0;
  int scored = 0;
  for (const auto& p : split_packets(stream.events, spec.t0, spec.t0 + spec.duration_us, kPacketUs)) {
    ukf.accept(p.events, p.t_end);
    const double theta = ukf.state()(kStateTheta);
    const double step = std::abs(wrap_axial(theta - prev));
    prev = theta;
    if (++k <= 10) continue;  // warm-up
    const double err = std::abs(wrap_axial(ukf.estimate().theta - blob_truth(spec, p.t_end).theta));
    out.max_step = std::max(out.max_step, step);
    out.max_axial_error = std::max(out.max_axial_error, err);
    sum_sq += err * err;
    ++scored;
    out.lost = out.lost || ukf.lost();
  }
  out.rms_axial_error = std::sqrt(sum_sq / std::max(scored, 1));
  out.gated = ukf.stats().gated;
  return out;
}

TEST(GaUkfOrientation, AxialHandlingKeepsANearCircularBlobSteady) {
  // GIVEN a static, nearly circular blob (σ 3.0 × 2.7 px) with its major axis vertical: noise
  // makes the measured major-axis angle flip between ≈ +π/2 and ≈ −π/2 and the axes trade places
  BlobSpec spec;
  spec.speed_px_per_s = 0.0;
  spec.x0 = 400;
  spec.y0 = 300;
  spec.sigma_major_px = 3.0;
  spec.sigma_minor_px = 2.7;
  spec.theta0_rad = 0.5 * kPi - 0.02;
  spec.duration_us = 400'000;
  spec.bit_rate_hz = 1000.0;
  GaUkf::Config axial;
  GaUkf::Config printed;
  printed.axial_orientation = false;
  GaUkf::Config printed_ungated = printed;
  printed_ungated.gate_chi2 = std::numeric_limits<double>::infinity();

  const OrientationRun a = run_orientation(spec, axial);
  const OrientationRun p = run_orientation(spec, printed);
  const OrientationRun u = run_orientation(spec, printed_ungated);
  std::printf("[ metric ] near-circular blob: axial max θ step %.3f rad, rms θ error %.3f rad; "
              "2π wrap: max θ step %.3f rad, rms θ error %.3f rad (ungated %.3f, %.3f)\n",
              a.max_step, a.rms_axial_error, p.max_step, p.rms_axial_error, u.max_step, u.rms_axial_error);
  // THEN with axial handling the orientation moves smoothly and stays near the (weakly
  // observable) truth
  EXPECT_LT(a.max_step, 0.4);
  EXPECT_LT(a.rms_axial_error, 0.45);
  EXPECT_EQ(a.gated, 0u);
  EXPECT_FALSE(a.lost);
  // and with the 2π wrap as printed the ≈π innovations swing θ by most of a radian in one packet
  // and leave it far off, whether or not the (centre-only) gate is on
  EXPECT_GT(p.max_step, 0.7);
  EXPECT_GT(p.rms_axial_error, 0.8);
  EXPECT_GT(u.max_step, 0.7);
}

TEST(GaUkfOrientation, RotatingBlobThroughTheWrapIsFollowed) {
  // GIVEN an elongated blob (σ 5 × 2 px) spinning at 4 rad/s: its major axis crosses ±π/2 twice
  // (θ runs 1.2 → 2.8 rad)
  BlobSpec spec;
  spec.speed_px_per_s = 800.0;
  spec.sigma_major_px = 5.0;
  spec.sigma_minor_px = 2.0;
  spec.theta0_rad = 1.2;
  spec.spin_rad_per_s = 4.0;
  spec.duration_us = 400'000;
  const OrientationRun a = run_orientation(spec, GaUkf::Config{});
  GaUkf::Config printed;
  printed.axial_orientation = false;
  const OrientationRun p = run_orientation(spec, printed);
  std::printf("[ metric ] spinning blob: axial max err %.3f rad gated %llu; 2π-wrap max err %.3f gated %llu\n",
              a.max_axial_error, static_cast<unsigned long long>(a.gated), p.max_axial_error,
              static_cast<unsigned long long>(p.gated));
  EXPECT_LT(a.max_axial_error, 0.15);
  EXPECT_EQ(a.gated, 0u);
  EXPECT_FALSE(a.lost);
  EXPECT_GT(p.max_axial_error, 0.5);
}

// ---------------------------------------------------------------------------------------------
// Support, loss, prediction, errors.

TEST(GaUkfLoss, LostAfterConfiguredPacketsWithoutSupport) {
  GaUkf::Config cfg;
  cfg.max_unsupported_packets = 5;
  GaUkf ukf(cfg);
  BlobEstimate init;
  init.x = 200;
  init.y = 200;
  ukf.reset(init);
  for (int k = 1; k <= 4; ++k) {
    ukf.accept({}, 4000 * k);
    EXPECT_FALSE(ukf.lost()) << k;
  }
  ukf.accept({}, 20'000);
  EXPECT_TRUE(ukf.lost());
  EXPECT_TRUE(ukf.estimate().valid);  // still a finite estimate, but lost
}

TEST(GaUkfLoss, LostWhenPositionUncertaintyGrows) {
  GaUkf::Config cfg;
  cfg.max_position_std_px = 10.0;
  cfg.max_unsupported_packets = 1000;
  GaUkf ukf(cfg);
  BlobEstimate init;
  init.x = 200;
  init.y = 200;
  ukf.reset(init);
  EXPECT_FALSE(ukf.lost());
  ukf.accept({}, 100'000);  // 0.1 s with 5000 px/s velocity uncertainty
  EXPECT_TRUE(ukf.lost());
  EXPECT_GT(ukf.estimate().position_std, 10.0);
}

TEST(GaUkfLoss, LostWhenTheBlobGrowsOntoTheBackground) {
  // GIVEN a track on a 2 px blob that is then fed only a wide cloud of background events (σ 40 px
  // around it, 400 per packet): the moments grow the blob packet after packet
  std::mt19937_64 rng(41);
  std::normal_distribution<double> spread(0.0, 40.0);
  std::vector<std::vector<Event>> packets;
  for (int k = 1; k <= 40; ++k) {
    std::vector<Event> p;
    for (int i = 0; i < 400; ++i) {
      const auto t = static_cast<TimeUs>((k - 1) * kPacketUs + (i * kPacketUs) / 400);
      p.push_back(Event{static_cast<std::uint16_t>(std::clamp(400.0 + spread(rng), 0.0, 1279.0)),
                        static_cast<std::uint16_t>(std::clamp(300.0 + spread(rng), 0.0, 719.0)), 1, 0, t});
    }
    packets.push_back(std::move(p));
  }
  const auto run = [&](double max_semi_axis_px, double& largest) {
    GaUkf::Config cfg;
    cfg.max_semi_axis_px = max_semi_axis_px;
    GaUkf ukf(cfg);
    BlobEstimate init;
    init.x = 400;
    init.y = 300;
    init.semi_major = init.semi_minor = 2.0;
    init.valid = true;
    ukf.reset(init);
    largest = 0.0;
    int k = 1;
    for (const std::vector<Event>& p : packets) {
      ukf.accept(p, static_cast<TimeUs>(k++) * kPacketUs);
      largest = std::max(largest, ukf.estimate().semi_major);
      if (ukf.lost()) return k - 1;
    }
    return 0;
  };
  // WHEN it is tracked with the default size limit and without one
  double largest_default = 0.0;
  double largest_unlimited = 0.0;
  const int lost_at = run(GaUkf::Config{}.max_semi_axis_px, largest_default);
  const int lost_unlimited = run(1e9, largest_unlimited);
  // THEN the default declares the track lost once it passes 30 px (so acquisition runs again),
  // which without the limit it never does in these 40 packets
  EXPECT_GT(lost_at, 0);
  EXPECT_GT(largest_default, 30.0);
  EXPECT_EQ(lost_unlimited, 0) << "largest " << largest_unlimited;
  EXPECT_GT(largest_unlimited, 30.0);
}

TEST(GaUkfPredict, ExtrapolatesWithConstantVelocityAndGrowsUncertainty) {
  const BlobSpec spec = moving_spec(BlobPath::kLine, 4000.0, 31);
  const BlobStream stream = generate_blob_events(spec);
  GaUkf ukf;
  ukf.reset(initial_from(spec));
  (void)score_track(ukf, spec, stream.events, kPacketUs, 0);
  const BlobEstimate now = ukf.estimate();
  const BlobEstimate later = ukf.predict(now.t + 4000);
  // The speed settles on the truth (averaged: per packet it carries ~100 px/s of noise).
  double mean_speed = 0.0;
  {
    GaUkf again;
    again.reset(initial_from(spec));
    int n = 0;
    for (const auto& p : split_packets(stream.events, spec.t0, spec.t0 + spec.duration_us, kPacketUs)) {
      again.accept(p.events, p.t_end);
      if (++n > 15) mean_speed += std::hypot(again.estimate().vx, again.estimate().vy);
    }
    mean_speed /= n - 15;
  }
  EXPECT_NEAR(later.x, now.x + now.vx * 0.004, 1e-9);
  EXPECT_NEAR(later.y, now.y + now.vy * 0.004, 1e-9);
  EXPECT_GT(later.position_std, now.position_std);
  EXPECT_EQ(later.t, now.t + 4000);
  std::printf("[ metric ] mean speed estimate %.1f px/s for 4000 px/s\n", mean_speed);
  EXPECT_NEAR(mean_speed, 4000.0, 40.0);
}

TEST(GaUkfErrors, MisuseThrowsAndLeavesTheStateAlone) {
  GaUkf ukf;
  EXPECT_THROW(ukf.accept({}, 10), std::logic_error);
  EXPECT_TRUE(ukf.lost());
  EXPECT_FALSE(ukf.estimate().valid);
  BlobEstimate init;
  init.t = 1000;
  init.x = 50;
  init.y = 60;
  ukf.reset(init);
  EXPECT_THROW(ukf.accept({}, 999), std::out_of_range);
  const std::vector<Event> unsorted{make_event(1500, 50, 60, 1), make_event(1200, 50, 60, 1)};
  EXPECT_THROW(ukf.accept(unsorted, 2000), std::out_of_range);
  EXPECT_EQ(ukf.time(), 1000);
  EXPECT_EQ(ukf.stats().packets, 0u);
  EXPECT_EQ(ukf.name(), "gaukf");
}

TEST(GaUkfErrors, ConfigIsValidated) {
  GaUkf::Config c;
  c.acceleration_noise_psd = -1.0;
  try {
    const GaUkf u(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "acceleration_noise_psd");
    EXPECT_NE(std::string(e.what()).find("px^2/s^3"), std::string::npos);
  }
  c = {};
  c.sigma_points.alpha = 0.0;
  EXPECT_THROW(GaUkf{c}, ConfigError);
  c = {};
  c.max_unsupported_packets = 0;
  EXPECT_THROW(GaUkf{c}, ConfigError);
  c = {};
  c.measurement.min_events = 0;
  EXPECT_THROW(GaUkf{c}, ConfigError);
  c = {};
  c.max_semi_axis_px = 0.0;
  EXPECT_THROW(GaUkf{c}, ConfigError);
  for (const double bad : {-0.1, 1.0, std::numeric_limits<double>::quiet_NaN()}) {
    c = {};
    c.min_support_fraction = bad;
    try {
      const GaUkf u(c);
      ADD_FAILURE() << "expected ConfigError for min_support_fraction " << bad;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), "min_support_fraction");
    }
  }
}

TEST(GaUkfTrend, MinorAxisTrendIsClampedAndStable) {
  // GIVEN a static blob, trend as printed (gain 1) and off (gain 0)
  BlobSpec spec;
  spec.speed_px_per_s = 0.0;
  spec.duration_us = 400'000;
  spec.noise_rate_hz = 0.0;
  const BlobStream stream = generate_blob_events(spec);
  for (const double gain : {0.0, 1.0}) {
    GaUkf::Config cfg;
    cfg.minor_axis_trend_gain = gain;
    GaUkf ukf(cfg);
    ukf.reset(initial_from(spec));
    const TrackScore s = score_track(ukf, spec, stream.events, kPacketUs, 25);
    std::printf("[ metric ] static blob, trend gain %.0f: axis rmse %.3f px\n", gain, s.axis_rmse_px);
    // THEN the axes settle on the blob's σ (plus the 1/12 px² pixel rounding) either way
    EXPECT_LT(s.axis_rmse_px, 0.25);
  }
}

}  // namespace
}  // namespace evlink::estimator
