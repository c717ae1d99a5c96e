// Closed-form footprint: flux conservation, centroid, second moments, over random shapes.
#include "evlink/render/footprint.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace evlink::render {
namespace {

struct Moments {
  double sum = 0.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
};

Moments moments(const std::vector<float>& v, PixelRect r) {
  Moments m;
  for (int j = 0; j < r.height; ++j) {
    for (int i = 0; i < r.width; ++i) {
      const double w = v[static_cast<std::size_t>(j * r.width + i)];
      m.sum += w;
      m.mean += w * Eigen::Vector2d(r.x + i, r.y + j);
    }
  }
  m.mean /= m.sum;
  for (int j = 0; j < r.height; ++j) {
    for (int i = 0; i < r.width; ++i) {
      const double w = v[static_cast<std::size_t>(j * r.width + i)];
      const Eigen::Vector2d d = Eigen::Vector2d(r.x + i, r.y + j) - m.mean;
      m.cov += w * d * d.transpose();
    }
  }
  m.cov /= m.sum;
  return m;
}

TEST(Footprint, ConservesFluxAndCentroidAndSecondMomentsOverRandomShapes) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 1000; ++trial) {
    Camera cam;
    // σ ≥ 0.6 px: below ~0.5 px the pixel-integrated centroid is biased towards pixel centres
    // ("pixel locking"), so these moment identities only hold for a sampled-enough PSF.
    cam.lens_blur_sigma_px = 0.6 + 1.2 * u(rng);
    cam.f_number = 2.8 + 5.2 * u(rng);
    cam.focus_distance_m = 0.5 + 10.0 * u(rng);
    Emitter e;
    const double z = 0.6 + 10.0 * u(rng);
    e.position_w = backproject(cam, Pose{}, Eigen::Vector2d(640.0 + 20.0 * u(rng), 360.0 + 20.0 * u(rng)), z);
    e.diameter_m = 0.001 + 0.01 * u(rng);
    e.tilt_rad = 1.2 * u(rng);
    e.tilt_axis_rad = 3.0 * u(rng);
    if (trial % 3 == 0) e.profile = {RadialRing{0.3 + 0.4 * u(rng), 1.0 + 3.0 * u(rng)}, RadialRing{1.0, 1.0}};
    const FootprintShape s = footprint_shape(cam, Pose{}, e);
    if (s.support_radius_px() > 30.0) continue;  // keep the test fast
    const PixelRect r = footprint_bounds(s);
    std::vector<float> out(r.area(), 0.0f);
    add_footprint(s, r, out);
    const Moments m = moments(out, r);
    EXPECT_NEAR(m.sum, s.flux_lux_px2, 2e-6 * s.flux_lux_px2) << "trial " << trial;
    EXPECT_NEAR(m.mean.x(), s.centre_px.x(), 1e-3) << "trial " << trial;
    EXPECT_NEAR(m.mean.y(), s.centre_px.y(), 1e-3) << "trial " << trial;
    // Pixel integration adds the box variance 1/12 per axis.
    const Eigen::Matrix2d expect = s.covariance_px2() + Eigen::Matrix2d::Identity() / 12.0;
    EXPECT_NEAR(m.cov(0, 0), expect(0, 0), 2e-3 + 1e-3 * expect(0, 0)) << "trial " << trial;
    EXPECT_NEAR(m.cov(1, 1), expect(1, 1), 2e-3 + 1e-3 * expect(1, 1)) << "trial " << trial;
    EXPECT_NEAR(m.cov(0, 1), expect(0, 1), 2e-3 + 1e-3 * expect(0, 0)) << "trial " << trial;
  }
}

TEST(Footprint, UniformDiskReportsItsRadiusAsSemiAxes) {
  Camera cam;
  cam.lens_blur_sigma_px = 0.0;
  cam.wavelength_nm = 300.0;
  cam.f_number = 0.7;  // tiny diffraction σ
  Emitter e;
  e.position_w = Eigen::Vector3d(0.0, 0.0, cam.focus_distance_m);
  e.diameter_m = 0.05;
  const FootprintShape s = footprint_shape(cam, Pose{}, e);
  const double r = focal_px(cam) * 0.025 / cam.focus_distance_m;
  EXPECT_NEAR(s.semi_axes_px().x(), r, 0.01 * r);
  EXPECT_NEAR(s.semi_axes_px().y(), r, 0.01 * r);
  EXPECT_EQ(s.ellipse_orientation_rad(), 0.0);
}

TEST(Footprint, TiltShrinksTheMinorAxisAlongTheTiltAxis) {
  Camera cam;
  cam.lens_blur_sigma_px = 0.05;
  Emitter e;
  e.position_w = Eigen::Vector3d(0.0, 0.0, 1.0);
  e.diameter_m = 0.01;
  e.tilt_rad = M_PI / 3.0;
  e.tilt_axis_rad = 0.4;
  const FootprintShape s = footprint_shape(cam, Pose{}, e);
  EXPECT_NEAR(s.emitter_semi_minor_px / s.emitter_semi_major_px, 0.5, 1e-12);
  EXPECT_NEAR(s.ellipse_orientation_rad(), 0.4, 1e-9);
  EXPECT_GT(s.semi_axes_px().x(), s.semi_axes_px().y());
}

TEST(Footprint, PixelIntegratedCentroidIsBiasedOnlyForSubPixelPsf) {
  // The discrete centroid of a pixel-integrated Gaussian locks towards the pixel centre when σ
  // is small; at the EVK4 default (σ ≈ 0.52 px) the bias is below 0.005 px.
  for (const double sigma : {0.52, 0.8, 1.5}) {
    FootprintShape s;
    s.visible = true;
    s.centre_px = Eigen::Vector2d(10.3, 10.6);
    s.psf_sigma_px = sigma;
    s.flux_lux_px2 = 1.0;
    s.disks = {FootprintDisk{0.05, 0.05, 1.0}};
    const PixelRect r{0, 0, 21, 21};
    std::vector<float> out(r.area(), 0.0f);
    add_footprint(s, r, out);
    const Moments m = moments(out, r);
    EXPECT_NEAR(m.mean.x(), 10.3, 0.005) << sigma;
    EXPECT_NEAR(m.mean.y(), 10.6, 0.005) << sigma;
  }
}

TEST(Footprint, PeakMatchesTheBrightestPixelOfALargeFootprint) {
  Camera cam;
  Emitter e;
  e.position_w = backproject(cam, Pose{}, Eigen::Vector2d(640.0, 360.0), cam.focus_distance_m / 10.0);
  e.diameter_m = 0.005;
  const FootprintShape s = footprint_shape(cam, Pose{}, e);  // defocused: broad and flat-topped
  ASSERT_GT(s.defocus_radius_px, 2.0);
  const PixelRect r = footprint_bounds(s);
  std::vector<float> out(r.area(), 0.0f);
  add_footprint(s, r, out);
  double peak = 0.0;
  for (const float v : out) peak = std::max(peak, static_cast<double>(v));
  EXPECT_NEAR(peak, s.peak_lux(), 0.05 * s.peak_lux());
}

TEST(Footprint, BehindTheCameraIsInvisibleAndAddsNothing) {
  Emitter e;
  e.position_w = Eigen::Vector3d(0.0, 0.0, -1.0);
  const FootprintShape s = footprint_shape(Camera{}, Pose{}, e);
  EXPECT_FALSE(s.visible);
  std::vector<float> out(16, 0.0f);
  add_footprint(s, PixelRect{0, 0, 4, 4}, out);
  for (const float v : out) EXPECT_EQ(v, 0.0f);
  EXPECT_THROW(add_footprint(s, PixelRect{0, 0, 4, 5}, out), std::invalid_argument);
}

}  // namespace
}  // namespace evlink::render
