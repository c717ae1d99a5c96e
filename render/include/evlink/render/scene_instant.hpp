// The scene at one instant, as plain data: what a renderer needs to compute the light reaching
// each pixel. sim::Scene fills it from a scenario at any time t (µs, sub-µs allowed); render/
// knows nothing about scenarios, events or time evolution.
//
// Light model: the sensor illuminance is additive,
//   I(pixel, t) = B(pixel, t) + Σ_j m_j(t) · F_j(pixel, t),
// where B is the background (backdrop, textured plane, distractor lights), m_j ∈ [0, 1] the
// modulation of transmitter j and F_j its footprint at full intensity. A transmitter's body is
// not opaque: the background behind a (tiny) LED is not occluded.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "evlink/render/camera.hpp"

namespace evlink::render {

/// A rectangle of pixels [x, x+width) × [y, y+height); may extend past the array.
struct PixelRect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
  [[nodiscard]] constexpr std::size_t area() const noexcept {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
  friend constexpr bool operator==(const PixelRect&, const PixelRect&) = default;
};

/// The whole array of a camera as a rect.
[[nodiscard]] constexpr PixelRect full_frame(const Camera& c) noexcept {
  return {0, 0, c.width_px, c.height_px};
}

/// One ring of a piecewise-constant radial emitter profile: relative radiance on
/// (previous ring's radius, radius_fraction] (radius_fraction of the emitter radius).
struct RadialRing {
  double radius_fraction = 1.0;     ///< outer radius of the ring / emitter radius, (0, 1]
  double relative_radiance = 1.0;   ///< radiance relative to the other rings, ≥ 0
};

/// A small emissive disk (LED or distractor lamp) facing the camera, optionally tilted.
struct Emitter {
  Eigen::Vector3d position_w = Eigen::Vector3d(0.0, 0.0, 1.0);  ///< centre in the world (m)
  double intensity_cd = 1.0;       ///< luminous intensity towards the camera at this instant (cd)
  double diameter_m = 0.005;       ///< emitter diameter (m)
  double tilt_rad = 0.0;           ///< tilt of the disk away from facing the camera (rad)
  double tilt_axis_rad = 0.0;      ///< image direction of the tilt axis (rad from +x towards +y)
  std::vector<RadialRing> profile{RadialRing{}};  ///< rings with increasing radius; last = 1
};

/// Reflectance image for the textured background plane (row-major, top row first, linear).
struct Texture {
  int width = 0;
  int height = 0;
  std::vector<float> reflectance;  ///< linear reflectance in [0, 1], width × height values
};

/// Background: a uniform Lambertian backdrop at infinity, optionally a textured plane in front
/// of it (facing the camera's initial pose), lit by scene_lux.
struct Background {
  double scene_lux = 300.0;        ///< illuminance on the background (lux), daylight included
  double reflectance = 0.18;       ///< backdrop reflectance (uniform part)
  std::shared_ptr<const Texture> texture;  ///< null → no textured plane
  Eigen::Vector3d plane_centre_w = Eigen::Vector3d(0.0, 0.0, 10.0);  ///< plane centre (m)
  Eigen::Matrix3d plane_axes_w = Eigen::Matrix3d::Identity();  ///< columns: plane right, down, normal
  double plane_width_m = 10.0;     ///< plane extent along its right axis (m)
  double plane_height_m = 10.0;    ///< plane extent along its down axis (m)
  double texture_gain = 1.0;       ///< multiplies the texture reflectance
};

/// Everything a renderer needs at one instant.
struct SceneInstant {
  double t_us = 0.0;                      ///< the instant (µs); informative
  Camera camera;
  Pose pose;                              ///< camera pose at t
  Background background;
  std::vector<Emitter> transmitters;      ///< LEDs at full intensity
  std::vector<double> modulation;         ///< m_j(t) ∈ [0, 1], one per transmitter
  std::vector<Emitter> distractors;       ///< background lights, intensity already at t
};

}  // namespace evlink::render
