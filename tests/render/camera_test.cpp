// Camera model: projection round trips, defocus geometry, photometry.
#include "evlink/render/camera.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <random>

#include "evlink/core/error.hpp"

namespace evlink::render {
namespace {

TEST(Camera, Evk4DefaultsGiveTheExpectedFocalLengthInPixels) {
  const Camera c;
  EXPECT_NEAR(focal_px(c), 8.0e-3 / 4.86e-6, 1e-9);
  // A drone at 8 m moving 20 m/s across the view: ≈ 4100 px/s (paper, §Experiments).
  EXPECT_NEAR(20.0 / 8.0 * focal_px(c), 4115.2, 0.1);
}

TEST(Camera, ProjectBackprojectRoundTrip) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Camera c;
  for (int trial = 0; trial < 1000; ++trial) {
    Pose pose;
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    pose.rotation_wc = Eigen::AngleAxisd(0.5 * u(rng), axis).toRotationMatrix();
    pose.position_w = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 3.0;
    const Eigen::Vector2d uv(640.0 + 600.0 * u(rng), 360.0 + 340.0 * u(rng));
    const double z = 0.2 + 50.0 * (1.0 + u(rng));
    const Eigen::Vector3d p = backproject(c, pose, uv, z);
    const Eigen::Vector2d back = project(c, pose, p);
    EXPECT_NEAR(back.x(), uv.x(), 1e-7);
    EXPECT_NEAR(back.y(), uv.y(), 1e-7);
    EXPECT_NEAR(to_camera(pose, p).z(), z, 1e-9);
  }
}

TEST(Camera, DefocusRadiusMatchesTheThinLensBlurCircle) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 1000; ++trial) {
    Camera c;
    c.focal_length_mm = 4.0 + 46.0 * u(rng);
    c.f_number = 1.4 + 14.6 * u(rng);
    c.focus_distance_m = 0.3 + 30.0 * u(rng);
    const double z = 0.2 + 100.0 * u(rng);
    const double f = c.focal_length_mm * 1e-3;
    // Thin lens: c = f² |z − zf| / (N z (zf − f)) (diameter, m).
    const double blur_diameter_m = f * f * std::abs(z - c.focus_distance_m) / (c.f_number * z * (c.focus_distance_m - f));
    EXPECT_NEAR(defocus_radius_px(c, z), 0.5 * blur_diameter_m / (c.pixel_pitch_um * 1e-6),
                1e-9 * (1.0 + defocus_radius_px(c, z)));
  }
}

TEST(Camera, DefocusRadiusScalesInverselyWithTheFNumber) {
  Camera c;
  c.focus_distance_m = 3.0;
  c.f_number = 2.8;
  const double r28 = defocus_radius_px(c, 1.0);
  for (const double n : {4.0, 5.6, 8.0}) {
    c.f_number = n;
    EXPECT_NEAR(defocus_radius_px(c, 1.0) * n, r28 * 2.8, 1e-12);
  }
  EXPECT_EQ(defocus_radius_px(c, 3.0), 0.0);
  c.focus_distance_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(defocus_radius_px(c, std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_GT(defocus_radius_px(c, 1.0), 0.0);
}

TEST(Camera, ApertureShiftSpansTheDefocusDisk) {
  Camera c;
  c.focus_distance_m = 2.0;
  for (const double z : {0.5, 1.0, 4.0, 50.0}) {
    EXPECT_NEAR(aperture_shift_px(c, z, Eigen::Vector2d(1.0, 0.0)).norm(), defocus_radius_px(c, z), 1e-12);
    // In (upright) pixel coordinates, points beyond focus shift with the lens point, nearer ones against it.
    EXPECT_EQ(aperture_shift_px(c, z, Eigen::Vector2d(1.0, 0.0)).x() > 0.0, z > 2.0);
  }
}

TEST(Camera, PointSourceFluxFollowsTheInverseSquareLaw) {
  const Camera c;
  const double f1 = point_flux_lux_px2(c, 1.0, 1.0);
  for (const double d : {2.0, 5.0, 15.0, 60.0}) EXPECT_NEAR(point_flux_lux_px2(c, 1.0, d) * d * d, f1, 1e-9 * f1);
  // 1 cd at 1 m through an f/2.8 8 mm lens: Φ = T π (f/2N)² = 0.9 π (1.4286 mm)² lm.
  const double expected_lm = 0.9 * M_PI * std::pow(8e-3 / 5.6, 2);
  EXPECT_NEAR(f1 * std::pow(4.86e-6, 2), expected_lm, 1e-12);
}

TEST(Camera, ExtendedSourceIlluminanceIsConsistentWithPointFlux) {
  // A uniformly bright disk of luminance L and radius r at distance d has I = L π r²; spread over
  // its image (radius f r / d) the point-source flux gives the camera-equation illuminance.
  const Camera c;
  const double lum = 5000.0;
  const double r = 0.01;
  const double d = 2.0;
  const double flux = point_flux_lux_px2(c, lum * M_PI * r * r, d);
  const double image_r = focal_px(c) * r / d;
  EXPECT_NEAR(flux / (M_PI * image_r * image_r), sensor_lux_from_luminance(c, lum), 1e-9 * flux);
  EXPECT_NEAR(sensor_lux_lambertian(c, 1000.0, 0.18), sensor_lux_from_luminance(c, 0.18 * 1000.0 / M_PI), 1e-12);
}

TEST(Camera, ValidateNamesTheFieldAndUnit) {
  Camera c;
  c.f_number = 0.1;
  try {
    validate(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "camera.f_number");
  }
  c = Camera{};
  c.focus_distance_m = 0.001;
  EXPECT_THROW(validate(c), ConfigError);
  EXPECT_NO_THROW(validate(Camera{}));
}

}  // namespace
}  // namespace evlink::render
