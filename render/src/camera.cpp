// Camera model; equations in camera.hpp.
#include "evlink/render/camera.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "evlink/core/error.hpp"

namespace evlink::render {

void validate(const Camera& c) {
  require(c.width_px >= 1 && c.height_px >= 1, "camera.width_px", "array must be at least 1×1 px");
  require(c.pixel_pitch_um > 0.1 && c.pixel_pitch_um < 100.0, "camera.pixel_pitch_um",
          "must be in (0.1, 100) µm");
  require(c.focal_length_mm > 0.5 && c.focal_length_mm < 2000.0, "camera.focal_length_mm",
          "must be in (0.5, 2000) mm");
  require(c.f_number >= 0.7 && c.f_number <= 64.0, "camera.f_number", "must be in [0.7, 64]");
  require(c.focus_distance_m > 1.01 * c.focal_length_mm * 1e-3, "camera.focus_distance_m",
          "must exceed the focal length (m)");
  require(c.transmission > 0.0 && c.transmission <= 1.0, "camera.lens_transmission", "must be in (0, 1]");
  require(c.lens_blur_sigma_px >= 0.0 && c.lens_blur_sigma_px <= 50.0, "camera.lens_blur_sigma_px",
          "must be in [0, 50] px");
  require(c.wavelength_nm >= 300.0 && c.wavelength_nm <= 1100.0, "camera.wavelength_nm",
          "must be in [300, 1100] nm");
  require(std::isfinite(c.principal_x_px) && std::isfinite(c.principal_y_px), "camera.principal_point_px",
          "must be finite (px)");
}

double focal_px(const Camera& c) noexcept { return c.focal_length_mm * 1e3 / c.pixel_pitch_um; }

double aperture_radius_m(const Camera& c) noexcept { return c.focal_length_mm * 1e-3 / (2.0 * c.f_number); }

double focus_factor(const Camera& c) noexcept {
  const double f = c.focal_length_mm * 1e-3;
  if (std::isinf(c.focus_distance_m)) return 1.0;
  return c.focus_distance_m / (c.focus_distance_m - f);
}

namespace {
double inverse_or_zero(double z) noexcept { return std::isinf(z) ? 0.0 : 1.0 / z; }
}  // namespace

double defocus_radius_px(const Camera& c, double depth_m) noexcept {
  return focal_px(c) * focus_factor(c) * aperture_radius_m(c) *
         std::abs(inverse_or_zero(depth_m) - inverse_or_zero(c.focus_distance_m));
}

Eigen::Vector2d aperture_shift_px(const Camera& c, double depth_m, const Eigen::Vector2d& a_unit) noexcept {
  const double s = focal_px(c) * focus_factor(c) * aperture_radius_m(c) *
                   (inverse_or_zero(c.focus_distance_m) - inverse_or_zero(depth_m));
  return a_unit * s;
}

double diffraction_sigma_px(const Camera& c) noexcept {
  return 0.42 * c.wavelength_nm * 1e-3 * c.f_number / c.pixel_pitch_um;
}

double psf_sigma_px(const Camera& c) noexcept {
  return std::hypot(c.lens_blur_sigma_px, diffraction_sigma_px(c));
}

double sensor_lux_from_luminance(const Camera& c, double luminance_cd_m2) noexcept {
  return std::numbers::pi * luminance_cd_m2 * c.transmission / (4.0 * c.f_number * c.f_number);
}

double sensor_lux_lambertian(const Camera& c, double scene_lux, double reflectance) noexcept {
  return reflectance * scene_lux * c.transmission / (4.0 * c.f_number * c.f_number);
}

double point_flux_lux_px2(const Camera& c, double intensity_cd, double distance_m) noexcept {
  const double a = aperture_radius_m(c);
  const double pitch_m = c.pixel_pitch_um * 1e-6;
  const double flux_lm = intensity_cd * c.transmission * std::numbers::pi * a * a / (distance_m * distance_m);
  return flux_lm / (pitch_m * pitch_m);
}

Eigen::Vector3d to_camera(const Pose& pose, const Eigen::Vector3d& p_w) noexcept {
  return pose.rotation_wc.transpose() * (p_w - pose.position_w);
}

Eigen::Vector2d project_camera(const Camera& c, const Eigen::Vector3d& p_c) noexcept {
  const double f = focal_px(c);
  return {f * p_c.x() / p_c.z() + c.principal_x_px, f * p_c.y() / p_c.z() + c.principal_y_px};
}

Eigen::Vector2d project(const Camera& c, const Pose& pose, const Eigen::Vector3d& p_w) noexcept {
  return project_camera(c, to_camera(pose, p_w));
}

Eigen::Vector3d backproject(const Camera& c, const Pose& pose, const Eigen::Vector2d& uv, double depth_m) noexcept {
  const double f = focal_px(c);
  const Eigen::Vector3d p_c((uv.x() - c.principal_x_px) / f * depth_m, (uv.y() - c.principal_y_px) / f * depth_m,
                            depth_m);
  return pose.rotation_wc * p_c + pose.position_w;
}

}  // namespace evlink::render
