// Scene → emulator irradiance source; behaviour in scene_source.hpp.
#include "evlink/sim/scene_source.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>

#include "evlink/core/error.hpp"

namespace evlink::sim {
namespace {

bool differs(double a, double b, double tol) { return std::abs(a - b) > tol * std::max({std::abs(a), std::abs(b), 1e-12}); }

bool same_shape(const render::FootprintShape& a, const render::FootprintShape& b, double tol) {
  if (a.disks.size() != b.disks.size() || differs(a.flux_lux_px2, b.flux_lux_px2, tol) ||
      differs(a.psf_sigma_px, b.psf_sigma_px, tol) || std::abs(a.orientation_rad - b.orientation_rad) > tol) {
    return false;
  }
  for (std::size_t k = 0; k < a.disks.size(); ++k) {
    if (differs(a.disks[k].semi_major_px, b.disks[k].semi_major_px, tol) ||
        differs(a.disks[k].semi_minor_px, b.disks[k].semi_minor_px, tol)) {
      return false;
    }
  }
  return true;
}

// Smallest even N with depth·π²/(4N²) ≤ tol: the linear-interpolation bound (h²/8)·max|f''| for
// f = (depth/2) cos ψ, ψ = 2θ, nodes 2π/N apart in ψ (see scene_source.hpp). At least 4 (two
// nodes per half period); tol ≥ 1e-6 and depth ≤ 1 give N ≤ 1572.
int flicker_samples(double depth, double tol) {
  const int n = static_cast<int>(std::ceil(std::numbers::pi * std::sqrt(depth / (4.0 * tol))));
  return std::max(4, n + (n & 1));
}

}  // namespace

SceneSource::SceneSource(const Scene& scene) : SceneSource(scene, Config{}) {}

SceneSource::SceneSource(const Scene& scene, const Config& config)
    : scene_(scene), config_(config), caches_(scene.transmitter_count()) {
  require(config.phase_step_px > 0.0 && config.phase_step_px <= 0.5, "phase_step_px", "must be in (0, 0.5] px");
  require(config.shape_tolerance > 0.0 && config.shape_tolerance < 0.5, "shape_tolerance", "must be in (0, 0.5)");
  require(config.flicker_tolerance >= 1e-6 && config.flicker_tolerance <= 0.1, "flicker_tolerance",
          "must be in [1e-6, 0.1] (fraction of the peak intensity)");
  // Flickering lamps are sources of their own (modulated, fixed footprint), but camera motion
  // moves the whole background across the array: the emulator's B is static and it drives only
  // the pixels under sources, so that would need a per-window resample of every pixel.
  require(config.allow_dynamic_background || !scene.camera_moving() || scene.distractor_count() == 0,
          "camera.ego_motion",
          "camera ego-motion with background.distractors is not supported: the moving background is warped "
          "as a plane and a backdrop at infinity, and the lamps' parallax is not modelled");
  if (scene.camera_moving() && !config.allow_dynamic_background && scene.instant(0.0).background.texture) {
    init_moving_background();
  }
  const render::Pose pose0 = scene.camera_pose(0.0);
  for (std::size_t d = 0; d < scene.distractor_count(); ++d) {
    if (!scene.distractor_flickers(d)) continue;
    const DistractorConfig& dc = scene.scenario().background.distractors[d];
    Flicker f;
    f.distractor = d;
    const render::FootprintShape shape = render::footprint_shape(scene.camera(), pose0, scene.distractor(d));
    f.visible = shape.visible && shape.flux_lux_px2 > 0.0;
    f.x_px = shape.centre_px.x();
    f.y_px = shape.centre_px.y();
    if (f.visible) {
      // Rendered once on the pixel grid at the exact centre: the emulator's read-out offset
      // (origin − centre) is then an integer and the bilinear weights are (1, 0, 0, 0).
      const render::PixelRect box = render::footprint_bounds(shape);
      const render::PixelRect grid{box.x - 1, box.y - 1, box.width + 2, box.height + 2};
      if (grid.width > 65535 || grid.height > 65535) {
        throw ConfigError("background.distractors[" + std::to_string(d) + "]",
                          "footprint wider than 65535 px: range_m (m), diameter_mm (mm) or defocus too large");
      }
      f.stencil.values.assign(grid.area(), 0.0F);
      render::add_footprint(shape, grid, f.stencil.values);
      f.stencil.width = static_cast<std::uint16_t>(grid.width);
      f.stencil.height = static_cast<std::uint16_t>(grid.height);
      f.stencil.origin_x = f.x_px - grid.x;
      f.stencil.origin_y = f.y_px - grid.y;
    }
    f.depth = dc.flicker_depth;
    f.omega_rad_us = std::numbers::pi * dc.flicker_hz * 1e-6;
    f.phase_rad = dc.phase_deg * (std::numbers::pi / 180.0);
    f.samples_per_period = flicker_samples(dc.flicker_depth, config.flicker_tolerance);
    f.step_us = 1e6 / (dc.flicker_hz * f.samples_per_period);
    f.offset_us = f.phase_rad / f.omega_rad_us;  // θ = kπ/N at t = k·step − φ/(π f)
    flickers_.push_back(std::move(f));
  }
}

Geometry SceneSource::geometry() const { return {scene_.camera().width_px, scene_.camera().height_px}; }

void SceneSource::background(std::span<float> out) const {
  render_background_rect(render::full_frame(scene_.camera()), out);
}

void SceneSource::render_background_rect(render::PixelRect r, std::span<float> out) const {
  std::unique_ptr<render::Renderer> renderer = scene_.make_renderer();
  render::SceneInstant s = scene_.instant(0.0);
  // A flickering lamp's constant part (1 − depth)·F_d stays in B; its varying part is a source.
  // instant() lists the distractors in scenario order.
  std::vector<render::Emitter> lights;
  for (std::size_t d = 0; d < s.distractors.size(); ++d) {
    if (!scene_.distractor_flickers(d)) {
      lights.push_back(s.distractors[d]);
      continue;
    }
    const double depth = scene_.scenario().background.distractors[d].flicker_depth;
    if (depth >= 1.0) continue;
    render::Emitter e = scene_.distractor(d);
    e.intensity_cd *= 1.0 - depth;
    lights.push_back(e);
  }
  s.distractors = std::move(lights);
  renderer->render_background(s, r, out);
}

void SceneSource::init_moving_background() {
  const render::Camera& cam = scene_.camera();
  const CameraConfig& cc = scene_.scenario().camera;
  const double f_px = cam.focal_length_mm * 1e3 / cam.pixel_pitch_um;
  const double half_diag = 0.5 * std::hypot(static_cast<double>(cam.width_px), static_cast<double>(cam.height_px));
  const double duration_s = static_cast<double>(scene_.scenario().duration_us) * 1e-6;
  // Image speed bounds: a turn at rate ω moves pixel r from the principal point by at most
  // ω·f·(1 + r²/f²) (about an axis in the image plane; less about the optical axis); a travel at
  // speed v past a plane at distance ≥ d by at most (v/d)·f·(1 + r²/f²).
  const double edge = 1.0 + (half_diag / f_px) * (half_diag / f_px);
  const double omega = cc.rotation_rate_deg_s.norm() * std::numbers::pi / 180.0;
  const render::Background bg = scene_.instant(0.0).background;
  const render::Pose p0 = scene_.camera_pose(0.0);
  const double v = cc.velocity_m_s.norm();
  const double dist = std::abs(bg.plane_axes_w.col(2).dot(bg.plane_centre_w - p0.position_w)) - v * duration_s;
  background_speed_px_s_ = omega * f_px * edge + (v > 0.0 ? v * f_px * edge / std::max(dist, 0.05) : 0.0);
  const int pad =
      static_cast<int>(std::clamp(std::ceil(background_speed_px_s_ * duration_s) + 4.0, 4.0, 1024.0));
  reference_rect_ = render::PixelRect{-pad, -pad, cam.width_px + 2 * pad, cam.height_px + 2 * pad};
  reference_.assign(reference_rect_.area(), 0.0F);
  render_background_rect(reference_rect_, reference_);
}

void SceneSource::background_at(double t_us, std::span<float> out) const {
  if (reference_.empty()) {
    background(out);
    return;
  }
  const render::Camera& cam = scene_.camera();
  require(out.size() == static_cast<std::size_t>(cam.width_px) * cam.height_px, "background_at",
          "output must have width x height values (px)");
  const double f_px = cam.focal_length_mm * 1e3 / cam.pixel_pitch_um;
  const double cx = cam.principal_x_px;
  const double cy = cam.principal_y_px;
  const render::Pose p0 = scene_.camera_pose(0.0);
  const render::Pose pt = scene_.camera_pose(t_us);
  const render::Background bg = scene_.instant(0.0).background;
  // Everything in the t = 0 camera frame: M turns a camera-t direction into it, c the camera-t
  // centre, the plane by its centre q, axes (right, down) and normal n.
  const Eigen::Matrix3d r0t = p0.rotation_wc.transpose();
  const Eigen::Matrix3d m = r0t * pt.rotation_wc;
  const Eigen::Vector3d c = r0t * (pt.position_w - p0.position_w);
  const Eigen::Vector3d q = r0t * (bg.plane_centre_w - p0.position_w);
  const Eigen::Vector3d right = r0t * bg.plane_axes_w.col(0);
  const Eigen::Vector3d down = r0t * bg.plane_axes_w.col(1);
  const Eigen::Vector3d n = r0t * bg.plane_axes_w.col(2);
  const double half_w = 0.5 * bg.plane_width_m;
  const double half_h = 0.5 * bg.plane_height_m;
  const double n_qc = n.dot(q - c);
  const int rw = reference_rect_.width;
  const int rh = reference_rect_.height;
  const auto ref_at = [&](double u, double v) -> float {
    // Bilinear read of the reference at array coordinates (u, v), clamped at its border.
    const double x = std::clamp(u - reference_rect_.x, 0.0, static_cast<double>(rw - 1));
    const double y = std::clamp(v - reference_rect_.y, 0.0, static_cast<double>(rh - 1));
    const int x0 = std::min(static_cast<int>(x), rw - 2 < 0 ? 0 : rw - 2);
    const int y0 = std::min(static_cast<int>(y), rh - 2 < 0 ? 0 : rh - 2);
    const int x1 = std::min(x0 + 1, rw - 1);
    const int y1 = std::min(y0 + 1, rh - 1);
    const double fx = x - x0;
    const double fy = y - y0;
    const float* r0 = reference_.data() + static_cast<std::size_t>(y0) * rw;
    const float* r1 = reference_.data() + static_cast<std::size_t>(y1) * rw;
    const double top = r0[x0] + (r0[x1] - r0[x0]) * fx;
    const double bottom = r1[x0] + (r1[x1] - r1[x0]) * fx;
    return static_cast<float>(top + (bottom - top) * fy);
  };
  // The ray direction is affine in the pixel coordinates: one column of M per pixel step.
  const Eigen::Vector3d step_x = m.col(0) / f_px;
  for (int y = 0; y < cam.height_px; ++y) {
    Eigen::Vector3d d = m * Eigen::Vector3d((0.0 - cx) / f_px, (y - cy) / f_px, 1.0);
    for (int x = 0; x < cam.width_px; ++x, d += step_x) {
      Eigen::Vector3d p = d;  // a direction: the backdrop at infinity
      const double nd = n.dot(d);
      if (nd != 0.0) {
        const double s = n_qc / nd;
        if (s > 0.0) {
          const Eigen::Vector3d hit = c + s * d;
          const Eigen::Vector3d rel = hit - q;
          if (std::abs(right.dot(rel)) <= half_w && std::abs(down.dot(rel)) <= half_h) p = hit;
        }
      }
      float value = reference_.front();  // seen behind the t = 0 camera: the backdrop (corner)
      if (p.z() > 1e-9) value = ref_at(f_px * p.x() / p.z() + cx, f_px * p.y() / p.z() + cy);
      out[static_cast<std::size_t>(y) * cam.width_px + x] = value;
    }
  }
}

const SceneSource::Stencil& SceneSource::stencil_for(std::size_t i, const render::FootprintShape& shape, int qx,
                                                      int qy) const {
  Cache& c = caches_[i];
  if (!same_shape(c.shape, shape, config_.shape_tolerance)) {
    c.retired.push_back(std::move(c.by_phase));
    if (c.retired.size() > 2) c.retired.erase(c.retired.begin());
    c.by_phase.clear();
    c.shape = shape;
  }
  std::unique_ptr<Stencil>& slot = c.by_phase[{qx, qy}];
  if (!slot) {
    // Grid aligned with pixel centres for a centre at phase (qx, qy)·step, one zero border.
    render::FootprintShape s = c.shape;
    s.centre_px = Eigen::Vector2d(qx * config_.phase_step_px, qy * config_.phase_step_px);
    const render::PixelRect box = render::footprint_bounds(s);
    const render::PixelRect grid{box.x - 1, box.y - 1, box.width + 2, box.height + 2};
    auto st = std::make_unique<Stencil>();
    st->values.assign(grid.area(), 0.0f);
    render::add_footprint(s, grid, st->values);
    st->width = static_cast<std::uint16_t>(grid.width);
    st->height = static_cast<std::uint16_t>(grid.height);
    st->origin_x = s.centre_px.x() - grid.x;
    st->origin_y = s.centre_px.y() - grid.y;
    slot = std::move(st);
  }
  return *slot;
}

emulator::TransmitterSample SceneSource::transmitter(std::size_t i, double t_us, emulator::Side side) const {
  if (i >= scene_.transmitter_count()) {
    const Flicker& f = flickers_.at(i - scene_.transmitter_count());
    emulator::TransmitterSample out;
    out.x_px = f.x_px;
    out.y_px = f.y_px;
    out.shape = emulator::TransmitterSample::Shape::kStencil;
    if (!f.visible) return out;  // m = 0: never drives a pixel
    // cos² θ is continuous: both sides are the same value, so the emulator sees no jump here.
    const double c = std::cos(f.omega_rad_us * t_us + f.phase_rad);
    out.modulation = c * c;
    out.stencil.values = f.stencil.values;
    out.stencil.width = f.stencil.width;
    out.stencil.height = f.stencil.height;
    out.stencil.origin_x = f.stencil.origin_x;
    out.stencil.origin_y = f.stencil.origin_y;
    out.stencil.scale = f.depth;
    return out;
  }
  const TransmitterModel& tx = scene_.transmitter(i);
  emulator::TransmitterSample out;
  const render::FootprintShape shape = tx.footprint(t_us);
  out.x_px = shape.centre_px.x();
  out.y_px = shape.centre_px.y();
  out.modulation = side == emulator::Side::kBefore
                       ? tx.light(std::nextafter(t_us, -std::numeric_limits<double>::infinity()))
                       : tx.light(t_us);
  out.shape = emulator::TransmitterSample::Shape::kStencil;
  if (!shape.visible) {
    out.modulation = 0.0;
    return out;
  }
  // Quantise the sub-pixel phase of the centre; the stencil grid holds whole-pixel offsets.
  const double fx = out.x_px - std::floor(out.x_px);
  const double fy = out.y_px - std::floor(out.y_px);
  const int qx = static_cast<int>(std::lround(fx / config_.phase_step_px));
  const int qy = static_cast<int>(std::lround(fy / config_.phase_step_px));
  const std::lock_guard lock(mutex_);
  const Stencil& st = stencil_for(i, shape, qx, qy);
  out.stencil.values = st.values;
  out.stencil.width = st.width;
  out.stencil.height = st.height;
  // The emulator reads cell (x − c) + origin: with c = n + f and the stencil made for n + q·step,
  // that is the stencil's own pixel grid shifted by the residual f − q·step (bilinearly).
  out.stencil.origin_x = st.origin_x;
  out.stencil.origin_y = st.origin_y;
  out.stencil.scale = shape.flux_lux_px2 / caches_[i].shape.flux_lux_px2;
  return out;
}

void SceneSource::breakpoints(double t0_us, double t1_us, std::vector<double>& out) const {
  for (std::size_t j = 0; j < scene_.transmitter_count(); ++j) {
    const std::span<const double> b = scene_.transmitter(j).breakpoints();
    auto lo = std::upper_bound(b.begin(), b.end(), t0_us);
    auto hi = std::lower_bound(b.begin(), b.end(), t1_us);
    out.insert(out.end(), lo, hi);
  }
  for (const Flicker& f : flickers_) {
    if (!f.visible) continue;
    // Samples k·h − offset in (t0, t1); the caller's vector is reused, so this does not allocate
    // once it has grown to a window's worth.
    auto k = static_cast<std::int64_t>(std::floor((t0_us + f.offset_us) / f.step_us));
    for (double t = static_cast<double>(k) * f.step_us - f.offset_us; t < t1_us;
         t = static_cast<double>(++k) * f.step_us - f.offset_us) {
      if (t > t0_us) out.push_back(t);
    }
  }
}

}  // namespace evlink::sim
