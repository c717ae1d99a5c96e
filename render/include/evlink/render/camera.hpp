// Camera model: pinhole projection, thin-lens defocus, Gaussian lens blur, photometry.
//
// Frames. World and camera frames are right-handed, x right, y down, z forward (the optical
// axis), metres. A pose holds R_wc (camera-to-world rotation) and the camera centre c_w:
//   p_c = R_wc^T (p_w − c_w).
// Pixel coordinates are continuous with pixel centres at integers (the Event convention: event
// (x, y) is the pixel whose centre is (x, y)): pixel (i, j) covers [i − ½, i + ½) × [j − ½, j + ½).
// With the default principal point ((W−1)/2, (H−1)/2) the optical axis hits the middle of the
// array.
//
// Projection (pinhole, square pixels):   u = f_px·x/z + c_x,   v = f_px·y/z + c_y,
//   f_px = f / pitch   (nominal focal length; focus breathing is ignored for intrinsics).
//
// Defocus (thin lens, focal length f, f-number N, aperture radius A = f/(2N), focused at Z_f).
// A lens point a (|a| ≤ A, in the lens plane) sees a point at depth Z shifted on the sensor by
//   δ(a) = f_px · k · a · (1/Z_f − 1/Z),   k = Z_f / (Z_f − f),
// so the defocus PSF is a uniform disk (pillbox) of radius
//   R_d = f_px · k · A · |1/Z − 1/Z_f|   (px)                                     [1, §5.3]
// which equals the thin-lens blur-circle radius c/2 = f²|Z − Z_f| / (2 N Z (Z_f − f)) / pitch.
//
// Lens blur: aberrations (lens_blur_sigma_px, a Gaussian) in quadrature with diffraction, whose
// Airy core is approximated by a Gaussian of σ_diff = 0.42 λ N (paraxial, NA = 1/(2N)) [2]:
//   σ = sqrt(σ_lens² + σ_diff²).
//
// Photometry (luminous units, colour-free). T = lens transmission, A_pix = pitch².
//   Extended Lambertian surface of luminance L (cd/m²):  E_sensor = π L T / (4 N²)   (lux)  [3]
//   with L = ρ E_scene / π for a surface of reflectance ρ under illuminance E_scene:
//                                                     E_sensor = ρ E_scene T / (4 N²)
//   Point source of luminous intensity I (cd) at distance d: flux into the aperture
//   Φ = I · T · π A² / d²  (lm), which spreads over the footprint; expressed per pixel area,
//   Φ / A_pix  (lux·px²) is the sum over pixels of the mean pixel illuminance. This is the
//   inverse-square law. Off-axis cos⁴ fall-off (natural vignetting) is not modelled.
// The irradiance unit everywhere in render/ is the mean illuminance over a pixel's area at the
// sensor, in lux ("lux at the sensor"). kElectronsPerLuxSecond converts it to a photo-electron
// rate per pixel.
//
// [1] E. Hecht, Optics, 5th ed., thin-lens imaging; W. J. Smith, Modern Optical Engineering, ch. 6.
// [2] B. Zhang, J. Zerubia, J.-C. Olivo-Marin, "Gaussian approximations of fluorescence microscope
//     point-spread function models", Applied Optics 46(10), 2007 (σ ≈ 0.21 λ / NA).
// [3] W. J. Smith, Modern Optical Engineering, "image illuminance" (camera equation).
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace evlink::render {

/// Pixel photo-electron rate per lux of sensor illuminance for a 4.86 µm pixel at 555 nm with an
/// effective quantum efficiency × fill factor of 0.5: 1 lx = 1/683 W/m² → 4.09e15 photons/(s·m²)
/// × (4.86 µm)² × 0.5 ≈ 4.8e4 e⁻/s. Scales with pitch²; only a guide for the emulator.
inline constexpr double kElectronsPerLuxSecond = 4.8e4;

/// Intrinsics, lens and photometric parameters of the camera (EVK4 defaults: IMX636, 8 mm lens).
struct Camera {
  std::uint16_t width_px = 1280;    ///< array width (px)
  std::uint16_t height_px = 720;    ///< array height (px)
  double pixel_pitch_um = 4.86;     ///< pixel pitch (µm)
  double focal_length_mm = 8.0;     ///< lens focal length (mm)
  double f_number = 2.8;            ///< f-number N (dimensionless)
  double focus_distance_m = 10.0;   ///< object distance in focus (m), > focal length
  double transmission = 0.9;        ///< lens transmission T (0, 1]
  double lens_blur_sigma_px = 0.5;  ///< Gaussian aberration blur (px), combined with diffraction
  double wavelength_nm = 555.0;     ///< wavelength for diffraction (nm)
  double principal_x_px = 639.5;    ///< principal point x (px; pixel centres at integers)
  double principal_y_px = 359.5;    ///< principal point y (px)
};

/// Throws ConfigError naming the field and its unit when a Camera value is out of range.
void validate(const Camera& camera);

/// Camera pose: rotation camera→world and camera centre in the world (m).
struct Pose {
  Eigen::Matrix3d rotation_wc = Eigen::Matrix3d::Identity();
  Eigen::Vector3d position_w = Eigen::Vector3d::Zero();
};

/// f / pitch (px).
[[nodiscard]] double focal_px(const Camera& c) noexcept;
/// Aperture (entrance pupil) radius A = f / (2N) (m).
[[nodiscard]] double aperture_radius_m(const Camera& c) noexcept;
/// k = Z_f / (Z_f − f): the thin-lens image-distance factor (dimensionless, ≥ 1).
[[nodiscard]] double focus_factor(const Camera& c) noexcept;
/// Defocus pillbox radius R_d for a point at depth z (px); z = +inf allowed.
[[nodiscard]] double defocus_radius_px(const Camera& c, double depth_m) noexcept;
/// Sensor shift of a point at depth z seen through the lens point a_unit·A (|a_unit| ≤ 1) (px).
[[nodiscard]] Eigen::Vector2d aperture_shift_px(const Camera& c, double depth_m,
                                                const Eigen::Vector2d& a_unit) noexcept;
/// Gaussian σ of the diffraction core, 0.42 λ N / pitch (px).
[[nodiscard]] double diffraction_sigma_px(const Camera& c) noexcept;
/// Total Gaussian PSF σ = sqrt(σ_lens² + σ_diff²) (px).
[[nodiscard]] double psf_sigma_px(const Camera& c) noexcept;
/// Sensor illuminance from an extended source of luminance L (cd/m²) (lux).
[[nodiscard]] double sensor_lux_from_luminance(const Camera& c, double luminance_cd_m2) noexcept;
/// Sensor illuminance from a Lambertian surface of reflectance ρ under illuminance E (lux).
[[nodiscard]] double sensor_lux_lambertian(const Camera& c, double scene_lux, double reflectance) noexcept;
/// Flux of a point source of intensity I (cd) at distance d (m), per pixel area (lux·px²).
[[nodiscard]] double point_flux_lux_px2(const Camera& c, double intensity_cd, double distance_m) noexcept;

/// World point → camera frame (m).
[[nodiscard]] Eigen::Vector3d to_camera(const Pose& pose, const Eigen::Vector3d& p_w) noexcept;
/// Camera-frame point (z > 0) → pixel coordinates (px).
[[nodiscard]] Eigen::Vector2d project_camera(const Camera& c, const Eigen::Vector3d& p_c) noexcept;
/// World point → pixel coordinates (px); the point must be in front of the camera.
[[nodiscard]] Eigen::Vector2d project(const Camera& c, const Pose& pose, const Eigen::Vector3d& p_w) noexcept;
/// Pixel (u, v) at depth z (m, along the optical axis) → world point (m).
[[nodiscard]] Eigen::Vector3d backproject(const Camera& c, const Pose& pose, const Eigen::Vector2d& uv,
                                          double depth_m) noexcept;

}  // namespace evlink::render
