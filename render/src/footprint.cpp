// Closed-form emitter footprint; equations in footprint.hpp.
#include "evlink/render/footprint.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "evlink/core/error.hpp"

namespace evlink::render {
namespace {

constexpr double kMinDepthM = 0.01;
constexpr double kMinSemiAxisPx = 1e-4;
constexpr double kSupportSigmas = 6.5;

double normal_cdf(double z) noexcept { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

// ∫ Φn(z) dz = z Φn(z) + φn(z).
double normal_cdf_integral(double z) noexcept {
  const double pdf = std::exp(-0.5 * z * z) * 0.5 * std::numbers::sqrt2 * std::numbers::inv_sqrtpi;
  return z * normal_cdf(z) + pdf;
}

double wrap_half_turn(double a) noexcept {
  // Map to (−π/2, π/2]: an ellipse axis is a line, not a direction.
  double w = std::remainder(a, std::numbers::pi);
  if (w <= -std::numbers::pi / 2) w += std::numbers::pi;
  return w;
}

}  // namespace

Eigen::Matrix2d FootprintShape::covariance_px2() const {
  const double c = std::cos(orientation_rad);
  const double s = std::sin(orientation_rad);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity() * (psf_sigma_px * psf_sigma_px);
  for (const FootprintDisk& d : disks) {
    Eigen::Matrix2d diag = Eigen::Matrix2d::Zero();
    diag(0, 0) = d.semi_major_px * d.semi_major_px / 4.0;
    diag(1, 1) = d.semi_minor_px * d.semi_minor_px / 4.0;
    cov += d.flux_fraction * (r * diag * r.transpose());
  }
  return cov;
}

Eigen::Vector2d FootprintShape::semi_axes_px() const {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(covariance_px2());
  const Eigen::Vector2d ev = eig.eigenvalues().cwiseMax(0.0);  // ascending
  return {2.0 * std::sqrt(ev(1)), 2.0 * std::sqrt(ev(0))};
}

double FootprintShape::ellipse_orientation_rad() const {
  const Eigen::Matrix2d cov = covariance_px2();
  if (std::abs(cov(0, 1)) < 1e-15 * (cov(0, 0) + cov(1, 1)) && std::abs(cov(0, 0) - cov(1, 1)) < 1e-12) {
    return 0.0;  // circular: orientation undefined, report 0
  }
  return wrap_half_turn(0.5 * std::atan2(2.0 * cov(0, 1), cov(0, 0) - cov(1, 1)));
}

double FootprintShape::peak_lux() const {
  const double two_s2 = 2.0 * psf_sigma_px * psf_sigma_px;
  double peak = 0.0;
  for (const FootprintDisk& d : disks) {
    const double ab = d.semi_major_px * d.semi_minor_px;
    const double x = ab / two_s2;
    // centre value of (uniform disk of area π ab) ⊛ G, with R² ≈ ab: (1 − e^{−x}) / (π ab)
    const double v = x < 1e-8 ? 1.0 / (std::numbers::pi * two_s2) : -std::expm1(-x) / (std::numbers::pi * ab);
    peak += d.flux_fraction * v;
  }
  return peak * flux_lux_px2;
}

double FootprintShape::support_radius_px() const {
  double a = 0.0;
  for (const FootprintDisk& d : disks) a = std::max(a, d.semi_major_px);
  return a + kSupportSigmas * psf_sigma_px + 0.5;
}

FootprintShape footprint_shape(const Camera& camera, const Pose& pose, const Emitter& emitter, double intensity_scale) {
  require(!emitter.profile.empty(), "led.profile", "needs at least one ring");
  FootprintShape s;
  const Eigen::Vector3d p_c = to_camera(pose, emitter.position_w);
  s.depth_m = p_c.z();
  s.distance_m = p_c.norm();
  s.visible = p_c.z() > kMinDepthM;
  s.psf_sigma_px = psf_sigma_px(camera);
  if (!s.visible) return s;
  s.centre_px = project_camera(camera, p_c);
  const double a = focal_px(camera) * 0.5 * emitter.diameter_m / p_c.z();
  s.emitter_semi_major_px = a;
  s.emitter_semi_minor_px = a * std::abs(std::cos(emitter.tilt_rad));
  s.orientation_rad = wrap_half_turn(emitter.tilt_axis_rad);
  s.defocus_radius_px = defocus_radius_px(camera, p_c.z());
  s.flux_lux_px2 = point_flux_lux_px2(camera, emitter.intensity_cd * intensity_scale, s.distance_m);

  // Rings → concentric uniform disks.
  double total = 0.0;
  double prev_r = 0.0;
  for (std::size_t k = 0; k < emitter.profile.size(); ++k) {
    const RadialRing& ring = emitter.profile[k];
    require(ring.radius_fraction > prev_r && ring.radius_fraction <= 1.0 + 1e-12, "led.profile",
            "ring radii must increase within (0, 1] (fraction of the emitter radius)");
    require(ring.relative_radiance >= 0.0, "led.profile", "relative radiance must be >= 0");
    total += ring.relative_radiance * (ring.radius_fraction * ring.radius_fraction - prev_r * prev_r);
    prev_r = ring.radius_fraction;
  }
  require(total > 0.0, "led.profile", "total radiance must be > 0");
  const double rd2 = s.defocus_radius_px * s.defocus_radius_px;
  for (std::size_t k = 0; k < emitter.profile.size(); ++k) {
    const RadialRing& ring = emitter.profile[k];
    const double next_l = k + 1 < emitter.profile.size() ? emitter.profile[k + 1].relative_radiance : 0.0;
    const double rho = ring.radius_fraction;
    const double w = (ring.relative_radiance - next_l) * rho * rho / total;
    if (w == 0.0) continue;
    const double ea = rho * s.emitter_semi_major_px;
    const double eb = rho * s.emitter_semi_minor_px;
    s.emitter_disks.push_back({ea, eb, w});
    s.disks.push_back({std::sqrt(ea * ea + rd2), std::sqrt(eb * eb + rd2), w});
  }
  return s;
}

PixelRect footprint_bounds(const FootprintShape& shape) {
  if (!shape.visible) return {};
  const double r = shape.support_radius_px();
  // Pixel i covers [i − ½, i + ½).
  const int x0 = static_cast<int>(std::floor(shape.centre_px.x() - r + 0.5));
  const int y0 = static_cast<int>(std::floor(shape.centre_px.y() - r + 0.5));
  const int x1 = static_cast<int>(std::floor(shape.centre_px.x() + r + 0.5)) + 1;
  const int y1 = static_cast<int>(std::floor(shape.centre_px.y() + r + 0.5)) + 1;
  return {x0, y0, x1 - x0, y1 - y0};
}

void add_footprint(const FootprintShape& shape, PixelRect rect, std::span<float> out, double scale) {
  if (out.size() != rect.area()) throw std::invalid_argument("add_footprint: out.size() != rect area");
  if (!shape.visible || shape.flux_lux_px2 * scale == 0.0) return;
  const PixelRect b = footprint_bounds(shape);
  const int x0 = std::max(b.x, rect.x);
  const int y0 = std::max(b.y, rect.y);
  const int x1 = std::min(b.x + b.width, rect.x + rect.width);
  const int y1 = std::min(b.y + b.height, rect.y + rect.height);
  if (x0 >= x1 || y0 >= y1) return;
  const int bw = x1 - x0;
  const int bh = y1 - y0;
  const double sigma = std::max(shape.psf_sigma_px, 1e-3);
  const double cx = shape.centre_px.x();
  const double cy = shape.centre_px.y();
  const double cphi = std::cos(shape.orientation_rad);
  const double sphi = std::sin(shape.orientation_rad);

  std::vector<double> acc(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh), 0.0);
  std::vector<double> disk_acc(acc.size());
  std::vector<double> gx(static_cast<std::size_t>(bw) + 1);
  std::vector<double> col(static_cast<std::size_t>(bw));
  std::vector<double> phiy(static_cast<std::size_t>(bh) + 1);
  const int row_reach = static_cast<int>(std::ceil(kSupportSigmas * sigma)) + 1;

  for (const FootprintDisk& d : shape.disks) {
    const double am = std::max(d.semi_major_px, kMinSemiAxisPx);
    const double bm = std::max(d.semi_minor_px, kMinSemiAxisPx);
    // M = R diag(1/a², 1/b²) Rᵀ
    const double ia2 = 1.0 / (am * am);
    const double ib2 = 1.0 / (bm * bm);
    const double m00 = cphi * cphi * ia2 + sphi * sphi * ib2;
    const double m01 = cphi * sphi * (ia2 - ib2);
    const double half_y = std::sqrt(am * am * sphi * sphi + bm * bm * cphi * cphi);
    const double half_w0 = 1.0 / std::sqrt(m00);  // chord half-width at the centre row
    const double shear = -m01 / m00;              // chord centre shift per unit dy
    const double h_y = std::min(0.25, sigma / 1.5);
    const int n = std::clamp(static_cast<int>(std::ceil(std::numbers::pi * half_y / h_y)), 16, 20000);
    const double dtheta = std::numbers::pi / n;
    std::fill(disk_acc.begin(), disk_acc.end(), 0.0);
    double area_q = 0.0;
    for (int k = 0; k < n; ++k) {
      const double theta = -std::numbers::pi / 2 + (k + 0.5) * dtheta;
      const double ct = std::cos(theta);
      const double dy = half_y * std::sin(theta);
      const double w_node = dtheta * half_y * ct;
      const double hw = half_w0 * ct;
      const double xc = cx + shear * dy;
      const double x_lo = xc - hw;
      const double x_hi = xc + hw;
      area_q += w_node * 2.0 * hw;
      const double y = cy + dy;
      // Column weights C_i = G(x_{i+1}) − G(x_i), G(X) = σ [K((X − x_lo)/σ) − K((X − x_hi)/σ)].
      for (int i = 0; i <= bw; ++i) {
        const double xb = x0 + i - 0.5;  // left edge of pixel x0 + i
        gx[static_cast<std::size_t>(i)] =
            sigma * (normal_cdf_integral((xb - x_lo) / sigma) - normal_cdf_integral((xb - x_hi) / sigma));
      }
      for (int i = 0; i < bw; ++i) {
        col[static_cast<std::size_t>(i)] = gx[static_cast<std::size_t>(i) + 1] - gx[static_cast<std::size_t>(i)];
      }
      const int j_lo = std::max(0, static_cast<int>(std::floor(y - row_reach)) - y0);
      const int j_hi = std::min(bh, static_cast<int>(std::ceil(y + row_reach)) - y0 + 2);
      if (j_lo >= j_hi) continue;
      for (int j = j_lo; j <= j_hi; ++j) {
        phiy[static_cast<std::size_t>(j)] = normal_cdf((y0 + j - 0.5 - y) / sigma);  // top edge of row y0 + j
      }
      for (int j = j_lo; j < j_hi; ++j) {
        const double ry = w_node * (phiy[static_cast<std::size_t>(j) + 1] - phiy[static_cast<std::size_t>(j)]);
        if (ry == 0.0) continue;
        double* rowp = disk_acc.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(bw);
        for (int i = 0; i < bw; ++i) rowp[i] += ry * col[static_cast<std::size_t>(i)];
      }
    }
    const double k_norm = d.flux_fraction / area_q;
    for (std::size_t q = 0; q < acc.size(); ++q) acc[q] += k_norm * disk_acc[q];
  }
  const double total = shape.flux_lux_px2 * scale;
  for (int j = 0; j < bh; ++j) {
    const std::size_t out_row = static_cast<std::size_t>(y0 + j - rect.y) * static_cast<std::size_t>(rect.width);
    for (int i = 0; i < bw; ++i) {
      out[out_row + static_cast<std::size_t>(x0 + i - rect.x)] +=
          static_cast<float>(total * acc[static_cast<std::size_t>(j) * static_cast<std::size_t>(bw) +
                                         static_cast<std::size_t>(i)]);
    }
  }
}

}  // namespace evlink::render
