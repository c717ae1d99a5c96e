// Helpers shared by the renderer tests: moments of a rendered tile.
#pragma once

#include <Eigen/Core>
#include <span>

#include "evlink/render/scene_instant.hpp"

namespace evlink::render::testing {

struct TileMoments {
  double sum = 0.0;                                    ///< Σ values (lux·px²)
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();      ///< centroid, pixel centres at integers (px)
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();       ///< second central moments (px²)
};

inline TileMoments tile_moments(std::span<const float> v, PixelRect r, double offset = 0.0) {
  TileMoments m;
  for (int j = 0; j < r.height; ++j) {
    for (int i = 0; i < r.width; ++i) {
      const double w = v[static_cast<std::size_t>(j * r.width + i)] - offset;
      m.sum += w;
      m.mean += w * Eigen::Vector2d(r.x + i, r.y + j);
    }
  }
  m.mean /= m.sum;
  for (int j = 0; j < r.height; ++j) {
    for (int i = 0; i < r.width; ++i) {
      const double w = v[static_cast<std::size_t>(j * r.width + i)] - offset;
      const Eigen::Vector2d d = Eigen::Vector2d(r.x + i, r.y + j) - m.mean;
      m.cov += w * d * d.transpose();
    }
  }
  m.cov /= m.sum;
  return m;
}

}  // namespace evlink::render::testing
