// Scene → emulator irradiance source; behaviour in scene_source.hpp.
#include "evlink/sim/scene_source.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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

}  // namespace

SceneSource::SceneSource(const Scene& scene) : SceneSource(scene, Config{}) {}

SceneSource::SceneSource(const Scene& scene, const Config& config)
    : scene_(scene), config_(config), caches_(scene.transmitter_count()) {
  require(config.phase_step_px > 0.0 && config.phase_step_px <= 0.5, "phase_step_px", "must be in (0, 0.5] px");
  require(config.shape_tolerance > 0.0 && config.shape_tolerance < 0.5, "shape_tolerance", "must be in (0, 0.5)");
  require(config.allow_dynamic_background || scene.background_static(), "background",
          "ego-motion or flickering lights change B(pixel, t); the emulator's background is static "
          "(set allow_dynamic_background to freeze it at t = 0)");
}

Geometry SceneSource::geometry() const { return {scene_.camera().width_px, scene_.camera().height_px}; }

void SceneSource::background(std::span<float> out) const {
  const render::PixelRect r = render::full_frame(scene_.camera());
  std::unique_ptr<render::Renderer> renderer = scene_.make_renderer();
  renderer->render_background(scene_.instant(0.0), r, out);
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
  const TransmitterModel& tx = scene_.transmitter(i);
  emulator::TransmitterSample out;
  const render::FootprintShape shape = tx.footprint(t_us);
  out.x_px = shape.centre_px.x();
  out.y_px = shape.centre_px.y();
  out.modulation = side == emulator::Side::kBefore
                       ? tx.modulation(std::nextafter(t_us, -std::numeric_limits<double>::infinity()))
                       : tx.modulation(t_us);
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
}

}  // namespace evlink::sim
