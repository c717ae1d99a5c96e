// Grid spatial filter: the first stage of the estimator.
//
// GA-UKF paper, Sec. "Proposed approach", the paragraph "Our overall approach is shown in Fig. ...":
// the spatial filter "divides the image into fixed grid cells with precomputed cell assignments and
// neighbor relationships, and processes only locally active cells and their neighbors", reducing
// about 30k to 1–2k events/s before the tracker. The paper gives no thresholds; this follows the
// reconstruction in research/algorithms.md §3.1 item 1: per packet, a cell is active when its count
// is at least max(n_min, ρ·max_count), and only the cells that the tracker's predicted region can
// reach are considered.
//
// Per packet (accept), in O(events + active cells · neighbours + ROI cells), never O(all cells):
//   1. each event's cell comes from two lookup tables (column offset by x, row offset by y), built
//      at construction; the grid is padded by neighbour_radius_cells on every side, so a neighbour
//      is "cell + fixed offset" with no border branches;
//   2. cells are counted, and every cell touched is remembered so that only those are reset;
//   3. cells with count ≥ threshold are active; each marks itself and its neighbours as kept;
//   4. a second pass copies the events of kept cells, in input order, to the owned output buffer.
// With a RegionOfInterest only cells whose rectangle meets the disc (roi.radius_px + roi_margin_px)
// are counted or kept, so the relative threshold is relative to the busiest cell *inside* the ROI:
// a bright distractor elsewhere cannot suppress the tracked LED.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "evlink/core/event.hpp"

namespace evlink::estimator {

/// Fixed partition of a sensor into square cells, padded by `pad_cells` cells on each side.
///
/// Cell indices are row-major in the padded grid. Real cells have col in [0, cols()) and row in
/// [0, rows()); padding cells (col or row outside) never receive a pixel, so code that looks at the
/// neighbours of a real cell needs no bounds checks. The last column/row of cells may be narrower
/// than cell_px when cell_px does not divide the sensor size.
class CellGrid {
 public:
  /// Throws ConfigError naming "geometry", "cell_px" or "neighbour_radius_cells" on bad values
  /// (cell_px in [1, max(width, height)] px; pad_cells in [0, 16] cells).
  CellGrid(Geometry geometry, int cell_px, int pad_cells);

  /// Cell of pixel (x, y). Precondition: geometry().contains(x, y).
  [[nodiscard]] std::uint32_t cell_of(std::uint16_t x, std::uint16_t y) const noexcept {
    return col_offset_[x] + row_offset_[y];
  }
  /// Cell at real or padding coordinates, col in [-pad, cols() + pad), row in [-pad, rows() + pad).
  [[nodiscard]] std::uint32_t cell_at(int col, int row) const noexcept {
    return static_cast<std::uint32_t>((row + pad_) * stride_ + (col + pad_));
  }
  /// Column and row of a cell (negative or ≥ cols()/rows() for padding cells).
  [[nodiscard]] int col_of(std::uint32_t cell) const noexcept {
    return static_cast<int>(cell % static_cast<std::uint32_t>(stride_)) - pad_;
  }
  [[nodiscard]] int row_of(std::uint32_t cell) const noexcept {
    return static_cast<int>(cell / static_cast<std::uint32_t>(stride_)) - pad_;
  }
  /// Whether a cell index is a real cell (not padding).
  [[nodiscard]] bool is_real(std::uint32_t cell) const noexcept;

  /// Signed index offsets of the (2·pad+1)² cells within Chebyshev distance pad of any cell,
  /// itself included (offset 0 comes first): the precomputed neighbour relationship.
  [[nodiscard]] std::span<const std::int32_t> neighbour_offsets() const noexcept { return neighbours_; }

  [[nodiscard]] Geometry geometry() const noexcept { return geometry_; }
  [[nodiscard]] int cell_px() const noexcept { return cell_px_; }
  [[nodiscard]] int pad() const noexcept { return pad_; }
  /// Real cells across and down.
  [[nodiscard]] int cols() const noexcept { return cols_; }
  [[nodiscard]] int rows() const noexcept { return rows_; }
  /// Index distance between vertically adjacent cells.
  [[nodiscard]] int stride() const noexcept { return stride_; }
  /// Cells including padding: the size of any per-cell array indexed by cell_of().
  [[nodiscard]] std::size_t cell_count() const noexcept { return cell_count_; }

 private:
  Geometry geometry_;
  int cell_px_;
  int pad_;
  int cols_;
  int rows_;
  int stride_;
  std::size_t cell_count_;
  std::vector<std::uint32_t> col_offset_;  ///< x → padded column (width entries)
  std::vector<std::uint32_t> row_offset_;  ///< y → padded row · stride (height entries)
  std::vector<std::int32_t> neighbours_;
};

/// The tracker's predicted region for the next packet: a disc in pixel coordinates.
struct RegionOfInterest {
  double x = 0.0;          ///< centre column (px)
  double y = 0.0;          ///< centre row (px)
  double radius_px = 0.0;  ///< radius (px, ≥ 0); the filter adds Config::roi_margin_px
};

/// An active cell of the last packet (real-cell coordinates, for acquisition and visualisation).
struct ActiveCell {
  std::uint16_t col = 0;     ///< cell column; pixels [col·cell_px, (col+1)·cell_px)
  std::uint16_t row = 0;     ///< cell row
  std::uint32_t events = 0;  ///< events of the packet in this cell
};

/// Event accounting of the filter. Every input event is exactly one of: retained (events_out),
/// out_of_bounds, outside_roi, rejected (in a cell that is neither active nor next to one) or
/// overflow, so events_in = events_out + out_of_bounds + outside_roi + rejected + overflow.
struct GridFilterStats {
  std::uint64_t packets = 0;
  std::uint64_t events_in = 0;
  std::uint64_t events_out = 0;     ///< retained
  std::uint64_t out_of_bounds = 0;  ///< x ≥ width or y ≥ height: dropped
  std::uint64_t outside_roi = 0;    ///< in a cell the ROI cannot reach
  std::uint64_t rejected = 0;       ///< in a cell that is neither active nor a neighbour of one
  std::uint64_t overflow = 0;       ///< kept, but the output buffer was full (counted, not silent)
  std::uint64_t active_cells = 0;   ///< active cells (summed over packets)

  /// Fraction of input events removed (0 when nothing came in).
  [[nodiscard]] double reduction() const noexcept {
    return events_in == 0 ? 0.0 : 1.0 - static_cast<double>(events_out) / static_cast<double>(events_in);
  }
  GridFilterStats& operator+=(const GridFilterStats& o) noexcept;
};

/// Per-packet grid spatial filter. One packet in (accept), its retained events out (generate).
class GridSpatialFilter {
 public:
  struct Config {
    Geometry geometry = kEvk4Geometry;  ///< sensor size (px)
    int cell_px = 16;                   ///< cell side (px), 1 … max(width, height)
    /// Absolute activity threshold: events of one packet in one cell (≥ 1). Uniform noise at
    /// 30k ev/s puts about 0.03 events per 16×16 cell into a 4 ms packet, so 3 is far above it.
    std::uint32_t min_events_per_cell = 3;
    /// Relative activity threshold, as a fraction of the busiest cell's count in [0, 1]: a cell is
    /// active when its count ≥ max(min_events_per_cell, ⌈relative_threshold · max count⌉).
    double relative_threshold = 0.1;
    /// Neighbourhood kept around an active cell (cells, 0 … 16; 1 = the 8-neighbourhood).
    int neighbour_radius_cells = 1;
    /// Added to RegionOfInterest::radius_px before the reachable cells are chosen (px, ≥ 0).
    double roi_margin_px = 8.0;
    /// Retained events one packet may produce (events, ≥ 1); allocated once. Beyond it events are
    /// counted in GridFilterStats::overflow.
    std::size_t output_capacity_events = std::size_t{1} << 18;
  };

  /// Validates config (ConfigError naming the field and its unit) and allocates everything.
  explicit GridSpatialFilter(const Config& config);

  /// Filters one packet. `roi` restricts the search to the tracker's predicted region (nullptr:
  /// the whole sensor). The events need not be time-sorted; the output keeps their order. The
  /// result replaces that of the previous packet. Throws std::invalid_argument when roi has a
  /// non-finite field or a negative radius.
  void accept(EventSpan packet, const RegionOfInterest* roi = nullptr);

  /// Retained events of the last packet, in input order. Valid until the next accept().
  [[nodiscard]] EventSpan generate() const noexcept { return {output_.data(), output_size_}; }

  /// Active cells of the last packet (unordered).
  [[nodiscard]] std::span<const ActiveCell> active_cells() const noexcept { return active_; }
  /// Activity threshold used for the last packet (events per cell; 0 when no event was counted).
  [[nodiscard]] std::uint32_t last_threshold() const noexcept { return last_threshold_; }

  /// Accounting of the last packet, and since construction (or reset_totals()).
  [[nodiscard]] const GridFilterStats& last_packet() const noexcept { return last_; }
  [[nodiscard]] const GridFilterStats& totals() const noexcept { return totals_; }
  void reset_totals() noexcept { totals_ = {}; }

  [[nodiscard]] const Config& config() const noexcept { return config_; }
  [[nodiscard]] const CellGrid& grid() const noexcept { return grid_; }
  /// Retained events one packet can hold (Config::output_capacity_events; never grows).
  [[nodiscard]] std::size_t output_capacity() const noexcept { return output_.size() - 1; }

 private:
  template <bool kWithRoi>
  void filter(EventSpan packet);
  void mark_roi(const RegionOfInterest& roi);

  Config config_;
  CellGrid grid_;
  std::vector<std::uint32_t> count_;       ///< per cell: events of this packet (0 between packets)
  std::vector<std::uint8_t> keep_;         ///< per cell: 1 = retain its events (0 between packets)
  std::vector<std::uint8_t> in_roi_;       ///< per cell: 1 = reachable from the ROI (0 between packets)
  std::vector<std::uint32_t> touched_;     ///< cells counted this packet
  std::vector<std::uint32_t> kept_cells_;  ///< cells with keep_ set this packet
  std::vector<std::uint32_t> roi_cells_;   ///< cells with in_roi_ set this packet
  std::vector<ActiveCell> active_;
  std::vector<Event> output_;  ///< capacity + 1 slots: the branch-free copy writes one past the end
  std::size_t output_size_ = 0;
  std::uint32_t last_threshold_ = 0;
  GridFilterStats last_;
  GridFilterStats totals_;
};

}  // namespace evlink::estimator
