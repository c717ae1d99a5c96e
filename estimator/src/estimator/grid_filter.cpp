// Grid spatial filter (GA-UKF paper, "Our overall approach ..." paragraph; research/algorithms.md
// §3.1 item 1). See grid_filter.hpp for the model.
#include "evlink/estimator/grid_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "evlink/core/error.hpp"

namespace evlink::estimator {

namespace {

constexpr int kMaxPadCells = 16;
// Cell indices are uint32 and neighbour offsets int32; keep every index well inside both.
constexpr std::size_t kMaxCells = std::size_t{1} << 30;
// Bound on the output buffer so that a typo cannot ask for terabytes (16 B per event).
constexpr std::size_t kMaxOutputEvents = std::size_t{1} << 28;

}  // namespace

CellGrid::CellGrid(Geometry geometry, int cell_px, int pad_cells)
    : geometry_(geometry), cell_px_(cell_px), pad_(pad_cells) {
  require(geometry.known(), "geometry", "width and height must be non-zero (px)");
  const int longest = std::max<int>(geometry.width, geometry.height);
  require(cell_px >= 1 && cell_px <= longest, "cell_px",
          "must be in [1, " + std::to_string(longest) + "] (px), got " + std::to_string(cell_px));
  require(pad_cells >= 0 && pad_cells <= kMaxPadCells, "neighbour_radius_cells",
          "must be in [0, " + std::to_string(kMaxPadCells) + "] (cells), got " + std::to_string(pad_cells));
  cols_ = (geometry.width + cell_px - 1) / cell_px;
  rows_ = (geometry.height + cell_px - 1) / cell_px;
  stride_ = cols_ + 2 * pad_;
  cell_count_ = static_cast<std::size_t>(stride_) * static_cast<std::size_t>(rows_ + 2 * pad_);
  require(cell_count_ <= kMaxCells, "cell_px", "is too small for this geometry (more than 2^30 cells)");

  col_offset_.resize(geometry.width);
  for (int x = 0; x < geometry.width; ++x)
    col_offset_[static_cast<std::size_t>(x)] = static_cast<std::uint32_t>(x / cell_px + pad_);
  row_offset_.resize(geometry.height);
  for (int y = 0; y < geometry.height; ++y) {
    row_offset_[static_cast<std::size_t>(y)] = static_cast<std::uint32_t>((y / cell_px + pad_) * stride_);
  }

  neighbours_.reserve(static_cast<std::size_t>((2 * pad_ + 1) * (2 * pad_ + 1)));
  neighbours_.push_back(0);
  for (int dr = -pad_; dr <= pad_; ++dr) {
    for (int dc = -pad_; dc <= pad_; ++dc) {
      if (dr != 0 || dc != 0) neighbours_.push_back(dr * stride_ + dc);
    }
  }
}

bool CellGrid::is_real(std::uint32_t cell) const noexcept {
  if (cell >= cell_count_) return false;
  const int col = col_of(cell);
  const int row = row_of(cell);
  return col >= 0 && col < cols_ && row >= 0 && row < rows_;
}

GridFilterStats& GridFilterStats::operator+=(const GridFilterStats& o) noexcept {
  packets += o.packets;
  events_in += o.events_in;
  events_out += o.events_out;
  out_of_bounds += o.out_of_bounds;
  outside_roi += o.outside_roi;
  rejected += o.rejected;
  overflow += o.overflow;
  active_cells += o.active_cells;
  return *this;
}

namespace {

const GridSpatialFilter::Config& validated(const GridSpatialFilter::Config& c) {
  require(c.min_events_per_cell >= 1, "min_events_per_cell", "must be at least 1 (events per cell per packet)");
  require(std::isfinite(c.relative_threshold) && c.relative_threshold >= 0.0 && c.relative_threshold <= 1.0,
          "relative_threshold", "must be in [0, 1] (fraction of the busiest cell's count)");
  require(std::isfinite(c.roi_margin_px) && c.roi_margin_px >= 0.0, "roi_margin_px", "must be finite and >= 0 (px)");
  require(c.output_capacity_events >= 1 && c.output_capacity_events <= kMaxOutputEvents, "output_capacity_events",
          "must be in [1, 2^28] (events)");
  return c;
}

}  // namespace

GridSpatialFilter::GridSpatialFilter(const Config& config)
    : config_(validated(config)), grid_(config.geometry, config.cell_px, config.neighbour_radius_cells) {
  const std::size_t cells = grid_.cell_count();
  count_.assign(cells, 0);
  keep_.assign(cells, 0);
  in_roi_.assign(cells, 0);
  // Each list holds a cell at most once per packet, so cell_count() bounds them: push_back on the
  // hot path never reallocates.
  touched_.reserve(cells);
  kept_cells_.reserve(cells);
  roi_cells_.reserve(cells);
  active_.reserve(cells);
  output_.resize(config_.output_capacity_events + 1);
}

void GridSpatialFilter::accept(EventSpan packet, const RegionOfInterest* roi) {
  active_.clear();
  output_size_ = 0;
  last_threshold_ = 0;
  last_ = {};
  last_.packets = 1;
  last_.events_in = packet.size();
  if (roi != nullptr) {
    if (!std::isfinite(roi->x) || !std::isfinite(roi->y) || !std::isfinite(roi->radius_px) || roi->radius_px < 0.0) {
      throw std::invalid_argument(
          "GridSpatialFilter::accept: RegionOfInterest needs finite x, y (px) and radius_px >= 0 (px)");
    }
    mark_roi(*roi);
    filter<true>(packet);
  } else {
    filter<false>(packet);
  }
  for (const std::uint32_t c : roi_cells_) in_roi_[c] = 0;
  roi_cells_.clear();
  totals_ += last_;
}

void GridSpatialFilter::mark_roi(const RegionOfInterest& roi) {
  const double r = roi.radius_px + config_.roi_margin_px;
  const double cell = grid_.cell_px();
  // Clamp in double before converting: a far-away or huge ROI must not overflow an int.
  const auto cell_range = [&](double centre, int n) {
    const double lo = std::clamp(std::floor((centre - r) / cell), -1.0, static_cast<double>(n));
    const double hi = std::clamp(std::floor((centre + r) / cell), -1.0, static_cast<double>(n));
    return std::pair<int, int>{std::max(0, static_cast<int>(lo)), std::min(n - 1, static_cast<int>(hi))};
  };
  const auto [col_lo, col_hi] = cell_range(roi.x, grid_.cols());
  const auto [row_lo, row_hi] = cell_range(roi.y, grid_.rows());
  const Geometry g = config_.geometry;
  for (int row = row_lo; row <= row_hi; ++row) {
    // Nearest pixel centre of the cell to the ROI centre decides whether the disc reaches it.
    const double y0 = row * cell;
    const double y1 = std::min((row + 1) * cell, static_cast<double>(g.height)) - 1.0;
    const double dy = roi.y - std::clamp(roi.y, y0, y1);
    for (int col = col_lo; col <= col_hi; ++col) {
      const double x0 = col * cell;
      const double x1 = std::min((col + 1) * cell, static_cast<double>(g.width)) - 1.0;
      const double dx = roi.x - std::clamp(roi.x, x0, x1);
      if (dx * dx + dy * dy <= r * r) {
        const std::uint32_t c = grid_.cell_at(col, row);
        in_roi_[c] = 1;
        roi_cells_.push_back(c);
      }
    }
  }
}

template <bool kWithRoi>
void GridSpatialFilter::filter(EventSpan packet) {
  const Geometry g = config_.geometry;

  // Pass 1: count events per cell, remembering the cells touched.
  std::uint64_t out_of_bounds = 0;
  std::uint64_t outside_roi = 0;
  for (const Event& e : packet) {
    if (e.x >= g.width || e.y >= g.height) {
      ++out_of_bounds;
      continue;
    }
    const std::uint32_t c = grid_.cell_of(e.x, e.y);
    if constexpr (kWithRoi) {
      if (in_roi_[c] == 0) {
        ++outside_roi;
        continue;
      }
    }
    if (count_[c]++ == 0) touched_.push_back(c);
  }
  last_.out_of_bounds = out_of_bounds;
  last_.outside_roi = outside_roi;
  const std::uint64_t counted = packet.size() - out_of_bounds - outside_roi;

  // Activity: count ≥ max(n_min, ⌈ρ · max count⌉). Active cells keep themselves and their
  // neighbours (inside the ROI when there is one). `kept` is the exact number of events that
  // pass 2 will retain, known before copying anything.
  std::uint32_t max_count = 0;
  for (const std::uint32_t c : touched_) max_count = std::max(max_count, count_[c]);
  std::uint64_t kept = 0;
  if (max_count > 0) {
    const auto relative = static_cast<std::uint32_t>(std::ceil(config_.relative_threshold * max_count));
    last_threshold_ = std::max(config_.min_events_per_cell, relative);
    const auto offsets = grid_.neighbour_offsets();
    for (const std::uint32_t c : touched_) {
      if (count_[c] < last_threshold_) continue;
      active_.push_back(
          {static_cast<std::uint16_t>(grid_.col_of(c)), static_cast<std::uint16_t>(grid_.row_of(c)), count_[c]});
      for (const std::int32_t off : offsets) {
        const auto n = static_cast<std::uint32_t>(static_cast<std::int64_t>(c) + off);
        if (keep_[n] != 0) continue;
        if constexpr (kWithRoi) {
          if (in_roi_[n] == 0) continue;
        }
        keep_[n] = 1;
        kept_cells_.push_back(n);
        kept += count_[n];
      }
    }
  }
  last_.active_cells = active_.size();

  // Pass 2: copy the kept events in input order.
  const std::size_t capacity = output_capacity();
  std::size_t n = 0;
  std::uint64_t overflow = 0;
  if (kept > 0 && kept <= capacity) {
    // Branch-free: every in-bounds event is written at out[n] and n advances only when it is kept.
    // n never exceeds `kept`, and output_ has one spare slot for the write after the last kept one.
    Event* out = output_.data();
    for (const Event& e : packet) {
      if (e.x >= g.width || e.y >= g.height) continue;
      out[n] = e;
      n += keep_[grid_.cell_of(e.x, e.y)];
    }
  } else if (kept > capacity) {
    for (const Event& e : packet) {
      if (e.x >= g.width || e.y >= g.height) continue;
      if (keep_[grid_.cell_of(e.x, e.y)] == 0) continue;
      if (n < capacity) {
        output_[n++] = e;
      } else {
        ++overflow;
      }
    }
  }
  output_size_ = n;
  last_.events_out = n;
  last_.overflow = overflow;
  last_.rejected = counted - kept;

  for (const std::uint32_t c : touched_) count_[c] = 0;
  for (const std::uint32_t c : kept_cells_) keep_[c] = 0;
  touched_.clear();
  kept_cells_.clear();
}

}  // namespace evlink::estimator
