// Footprint evaluation for TransmitterSample (model in irradiance_source.hpp).
#include "evlink/sim/emulator/irradiance_source.hpp"

#include <algorithm>
#include <cmath>

namespace evlink::sim::emulator {

double TransmitterSample::radius_px() const noexcept {
  if (shape == Shape::kGaussian) return gaussian.cutoff_sigmas * std::max(gaussian.sigma_major_px, gaussian.sigma_minor_px);
  // Farthest grid corner from the centre (+1 px for the bilinear support).
  const double wx = std::max(stencil.origin_x, static_cast<double>(stencil.width) - 1.0 - stencil.origin_x) + 1.0;
  const double wy = std::max(stencil.origin_y, static_cast<double>(stencil.height) - 1.0 - stencil.origin_y) + 1.0;
  return std::hypot(wx, wy);
}

double TransmitterSample::footprint(double dx, double dy) const noexcept {
  if (shape == Shape::kGaussian) {
    const GaussianFootprint& g = gaussian;
    double a = dx / g.sigma_major_px;
    double b = dy / g.sigma_minor_px;
    if (g.angle_rad != 0.0) {
      const double c = std::cos(g.angle_rad);
      const double s = std::sin(g.angle_rad);
      a = (dx * c + dy * s) / g.sigma_major_px;
      b = (-dx * s + dy * c) / g.sigma_minor_px;
    }
    const double q2 = a * a + b * b;
    const double qc2 = g.cutoff_sigmas * g.cutoff_sigmas;
    if (q2 >= qc2) return 0.0;
    const double floor = std::exp(-0.5 * qc2);
    return g.peak_lux * (std::exp(-0.5 * q2) - floor) / (1.0 - floor);
  }
  const StencilFootprint& st = stencil;
  const double gx = dx + st.origin_x;
  const double gy = dy + st.origin_y;
  const double fx = std::floor(gx);
  const double fy = std::floor(gy);
  const auto ix = static_cast<long>(fx);
  const auto iy = static_cast<long>(fy);
  const double tx = gx - fx;
  const double ty = gy - fy;
  auto at = [&](long i, long j) -> double {
    if (i < 0 || j < 0 || i >= st.width || j >= st.height) return 0.0;
    return static_cast<double>(st.values[static_cast<std::size_t>(j) * st.width + static_cast<std::size_t>(i)]);
  };
  const double v = (1 - tx) * (1 - ty) * at(ix, iy) + tx * (1 - ty) * at(ix + 1, iy) + (1 - tx) * ty * at(ix, iy + 1) +
                   tx * ty * at(ix + 1, iy + 1);
  return st.scale * v;
}

}  // namespace evlink::sim::emulator
