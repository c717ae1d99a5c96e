#include "evlink/estimator/euclidean_ukf.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "evlink/estimator/ga_ukf.hpp"
#include "testing/blob_generator.hpp"

namespace evlink::estimator {
namespace {

using evlink::testing::BlobPath;
using evlink::testing::BlobSpec;
using evlink::testing::BlobStream;
using evlink::testing::blob_truth;
using evlink::testing::generate_blob_events;
using evlink::testing::score_track;
using evlink::testing::split_packets;
using evlink::testing::TrackScore;

constexpr TimeUs kPacketUs = 4000;

BlobEstimate initial_from(const BlobSpec& spec) {
  const evlink::testing::BlobTruth g = blob_truth(spec, spec.t0);
  BlobEstimate e;
  e.t = spec.t0;
  e.x = g.x;
  e.y = g.y;
  e.semi_major = spec.sigma_major_px;
  e.semi_minor = spec.sigma_minor_px;
  e.theta = spec.theta0_rad;
  e.valid = true;
  return e;
}

TEST(EuclideanUkf, TracksAPlainMovingBlobLikeTheGaUkf) {
  // GIVEN a blob whose orientation never nears the wrap: the ablation is a working tracker
  BlobSpec spec;
  spec.speed_px_per_s = 5000.0;
  spec.duration_us = 160'000;
  const BlobStream stream = generate_blob_events(spec);
  EuclideanUkf ukf;
  ukf.reset(initial_from(spec));
  const TrackScore s = score_track(ukf, spec, stream.events, kPacketUs, 10);
  std::printf("[ metric ] euclidean ukf line 5000 px/s: rmse %.3f px\n", s.rmse_px);
  EXPECT_LT(s.rmse_px, 1.0);
  EXPECT_FALSE(s.lost);
  EXPECT_EQ(ukf.name(), "ukf");
}

TEST(EuclideanUkf, SmallUncertainBlobsGiveNonPositiveAxisSigmaPoints) {
  // GIVEN a distant LED (σ 0.7 px) and an acquisition unsure of its size (log-std 1.0)
  BlobSpec spec;
  spec.speed_px_per_s = 500.0;
  spec.sigma_major_px = 0.7;
  spec.sigma_minor_px = 0.7;
  spec.duration_us = 80'000;
  const BlobStream stream = generate_blob_events(spec);
  BlobUkfConfig cfg;
  cfg.initial_log_axis_std = 1.0;
  EuclideanUkf naive(cfg);
  GaUkf geometric(cfg);
  naive.reset(initial_from(spec));
  geometric.reset(initial_from(spec));
  double ga_min_axis = 1e9;
  for (const auto& p : split_packets(stream.events, spec.t0, spec.t0 + spec.duration_us, kPacketUs)) {
    naive.accept(p.events, p.t_end);
    geometric.accept(p.events, p.t_end);
    ga_min_axis = std::min(ga_min_axis, geometric.estimate().semi_minor);
  }
  // THEN the naive filter's sigma points leave the physical region (λ <= 0: 0.7 − √2·0.7 < 0),
  // while exp(log λ) keeps every GA-UKF axis positive
  std::printf("[ metric ] small blob: %llu naive sigma points with an axis <= 0\n",
              static_cast<unsigned long long>(naive.nonpositive_axis_sigma_points()));
  EXPECT_GT(naive.nonpositive_axis_sigma_points(), 0u);
  EXPECT_GT(ga_min_axis, 0.0);
  EXPECT_TRUE(geometric.estimate().valid);
}

TEST(EuclideanUkf, OrientationThroughTheWrapGoesTheLongWay) {
  // GIVEN an elongated blob (σ 5 × 2 px) spinning at 4 rad/s through θ = π/2, where the measured
  // major-axis angle jumps from +π/2 to −π/2
  BlobSpec spec;
  spec.speed_px_per_s = 800.0;
  spec.sigma_major_px = 5.0;
  spec.sigma_minor_px = 2.0;
  spec.theta0_rad = 1.2;
  spec.spin_rad_per_s = 4.0;
  spec.duration_us = 400'000;
  const BlobStream stream = generate_blob_events(spec);
  EuclideanUkf naive;
  GaUkf geometric;
  naive.reset(initial_from(spec));
  geometric.reset(initial_from(spec));
  double naive_err = 0.0;
  double ga_err = 0.0;
  double naive_max_step = 0.0;
  double prev = spec.theta0_rad;
  int k = 0;
  for (const auto& p : split_packets(stream.events, spec.t0, spec.t0 + spec.duration_us, kPacketUs)) {
    naive.accept(p.events, p.t_end);
    geometric.accept(p.events, p.t_end);
    const double truth = blob_truth(spec, p.t_end).theta;
    const double naive_theta = naive.state()(kStateTheta);  // unwrapped
    naive_max_step = std::max(naive_max_step, std::abs(naive_theta - prev));
    prev = naive_theta;
    if (++k <= 5) continue;
    naive_err = std::max(naive_err, std::abs(wrap_axial(naive.estimate().theta - truth)));
    ga_err = std::max(ga_err, std::abs(wrap_axial(geometric.estimate().theta - truth)));
  }
  std::printf("[ metric ] spinning blob: euclidean max θ error %.3f rad (largest step %.3f), ga-ukf %.3f rad\n",
              naive_err, naive_max_step, ga_err);
  // THEN the naive filter chases the −π innovation back through 0 (a large swing and a large
  // error), while the GA-UKF follows
  EXPECT_GT(naive_err, 1.0);
  EXPECT_GT(naive_max_step, 0.5);
  EXPECT_LT(ga_err, 0.15);
}

TEST(EuclideanUkf, DegeneratePacketsStayFinite) {
  EuclideanUkf ukf;
  BlobEstimate init;
  init.x = 300;
  init.y = 200;
  init.semi_major = init.semi_minor = 2.0;
  ukf.reset(init);
  ukf.accept({}, 4000);
  std::vector<Event> pixel;
  for (int i = 0; i < 300; ++i) pixel.push_back(make_event(4000 + i, 300, 200, i % 2));
  ukf.accept(pixel, 8000);
  const BlobEstimate e = ukf.estimate();
  EXPECT_TRUE(std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.theta));
  EXPECT_GT(e.semi_minor, 0.0);
}

TEST(EuclideanUkf, MisuseThrows) {
  EuclideanUkf ukf;
  EXPECT_THROW(ukf.accept({}, 10), std::logic_error);
  BlobEstimate init;
  init.t = 100;
  ukf.reset(init);
  EXPECT_THROW(ukf.accept({}, 50), std::out_of_range);
  BlobUkfConfig bad;
  bad.gate_chi2 = 0.0;
  EXPECT_THROW(EuclideanUkf{bad}, ConfigError);
}

}  // namespace
}  // namespace evlink::estimator
