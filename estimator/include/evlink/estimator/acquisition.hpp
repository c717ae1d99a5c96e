// Acquisition: find a blinking transmitter with no prior.
//
// Origin: the flicker-index blob detector of the authors' earlier pipeline (research/algorithms.md
// §3, `tracker.py`: per pixel I = N / (B + |Σp|) over a 1 s window; a blinking LED gives balanced
// ON/OFF events, moving edges and single events do not), and §3.1 item 1 ("initialise tracks from the
// densest component with a high flicker index"). The GA-UKF paper itself (Sec. "Proposed approach")
// assumes a track exists; this is the stage that creates one.
//
// Model. Over a sliding window of window_us, every pixel counts its events, its ON events and its
// polarity flips: an event whose polarity differs from the previous event of the same pixel, at most
// max_flip_gap_us earlier and at least min_flip_interval_us after the pixel's previous counted flip.
// A pixel is *flickering* when it has at least min_flips_per_pixel flips in the window. Counting
// flips rather than balance alone separates the three sources sharply:
//   - a blinking LED: every pixel of the blob flips twice per blink period; with the interval rule
//     that is min(2·f, 1/min_flip_interval_us) flips per second: 60 in a 30 ms window at 1 kHz,
//     120 at 2–10 kHz;
//   - a moving edge or bar: each pixel sees a burst of ON events and, later, a burst of OFF events.
//     A wrong-polarity event inside a burst (sensor noise) flips the polarity, but all flips of one
//     burst (shorter than min_flip_interval_us) count once, so a pixel gets at most 3 flips (burst,
//     ON→OFF change, burst), and none for the change when the bursts are more than
//     max_flip_gap_us apart;
//   - background noise (~0.03 events per pixel per second at 30k ev/s): almost never two events at
//     one pixel within the window.
// A hot pixel flickers but is alone: flickering pixels count (are *supported*) only when at least
// min_flickering_neighbours of their 8 neighbours flicker too, so isolated ones (hot pixels) and
// stray pairs (where two passing edges happen to cross) are rejected. A candidate needs min_pixels
// supported pixels, packed like a blob: fill = pixels / (π·radius²) ≥ min_fill (≈ 1 for a disc,
// ≈ 0.2 for the trail of an LED moving 3000 px/s, ≈ 0.003 for a few stray pixels spread over a
// large component).
//
// Limits. A pixel must stay inside the moving blob for a few blink periods: at the defaults a
// 2–6 px LED is found reliably up to ~1000 px/s, and in most cases at 3000 px/s (the trail then
// inflates radius_px). Two transmitters closer than about one cell merge into one candidate.
//
// Cells (cell_px, as in the grid filter) keep the number of their flickering pixels, maintained
// incrementally, and the set of cells with at least one; detect() joins 8-connected such cells into
// components, scans only their pixels, and reports for each component the centroid and spread of its
// supported flickering pixels (unweighted, so a hot pixel inside a blob does not pull the centroid):
//   score = pixels · balance,  balance = 2·min(ON, OFF) / (ON + OFF) ∈ [0, 1]
// where ON/OFF are the window's events of those pixels. Per event the cost is O(1) (one pixel update,
// one window push and the eviction of expired events); detect() costs O(flickering cells · cell_px²).
//
// Dense-burst fallback (Config::dense_fallback). On an emulated EVK4 at 5–10 kHz the pixels do not
// follow the blinking one by one (their bandwidth at indoor light is a few hundred Hz): a pixel
// sees one burst of ON events when the moving LED arrives and one of OFF events when it leaves,
// so no pixel flickers. Pooled over the blob, though, the events come in bursts in step with the
// bits (the pixels of the leading edge fire only while the LED is on). So when no flickering
// candidate is found, detect() takes the events of the last dense_window_us, finds the 3×3-cell
// block with the most (≥ dense_min_events and ≥ dense_min_contrast × a mean block), bins that
// block's events in burst_bin_us and requires an index of dispersion (variance / mean of the
// bin counts) ≥ dense_min_dispersion / balance', balance' = 0.5 + min(ON, OFF) / (ON + OFF): a
// moving edge or noise is a steady (Poisson or more regular) stream with dispersion ≈ 1, a
// blinking LED switches between a high rate and none. The position is the centroid of the block's
// ON events in the last quarter of the window (the LED moves up to 40 px in 4 ms at 10 000 px/s;
// OFF events trail behind it), whose spread must stay below dense_max_radius_px (the leading edge
// of a bar is long), and the velocity the displacement between the centroids of the first
// quarter and the last (ON events both).
//
// Moving transmitters. The flickering pixels of an LED that moves during the window lie along
// its path, and their centroid is the middle of that path: at 6000 px/s, 12 px behind the LED
// after one 4 ms packet, up to 90 px after the 30 ms window. So a flicker detection is then
// moved to where the LED is now: over the last dense_window_us, the ON events within
// max(2·radius_px, 4) px of the centroid, split by count into quarters; the position is the
// centroid of the last quarter and the velocity the displacement from the first quarter over
// their mean time difference (when it exceeds a tenth of dense_window_us and each quarter holds
// ≥ 8 events; else the centroid and velocity stay). A static LED keeps its centroid.
//
// Use in the pipeline. At start, and whenever the tracker reports its track lost: call reset(), then
// feed every raw packet (not the ROI-filtered one: there is no ROI yet) to accept() and call detect()
// after each; once it returns a detection (this needs about window_us of data), initialise the tracker
// at (x, y) with radius_px and stop feeding acquisition. Loss detection itself belongs to the tracker.
// Further candidates (other transmitters) are in candidates(), best first.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/estimator/circular_buffer.hpp"
#include "evlink/estimator/grid_filter.hpp"

namespace evlink::estimator {

/// A blinking transmitter found by Acquisition.
struct Detection {
  double x = 0.0;             ///< column of the transmitter now (px): the flickering pixels'
                              ///< centroid moved to the latest ON events ("Moving transmitters")
  double y = 0.0;             ///< row (px)
  double radius_px = 0.0;     ///< spread: √(2·(σx² + σy²)), the radius of a uniform disc with it (px, ≥ 0.5)
  double score = 0.0;         ///< pixels · ON/OFF balance (pixels); compared with Config::min_score
  double on_off_ratio = 0.0;  ///< ON / OFF events of those pixels in the window (+inf without OFF)
  double fill = 0.0;          ///< pixels / (π·radius_px²): ≈ 1 for a disc, lower for a smeared trail
  std::uint32_t pixels = 0;   ///< supported flickering pixels (dense detections: 0)
  std::uint32_t events = 0;   ///< their events in the window
  double vx = 0.0;            ///< velocity estimate (px/s; 0 when it could not be measured)
  double vy = 0.0;
  bool dense = false;         ///< found by the dense-burst fallback, not by per-pixel flicker
};

/// Counters since construction.
struct AcquisitionStats {
  std::uint64_t events_in = 0;        ///< events given to accept()
  std::uint64_t out_of_bounds = 0;    ///< x ≥ width or y ≥ height: ignored
  std::uint64_t window_overflow = 0;  ///< evicted before expiry because the window was full
};

/// Sliding-window flicker detector. accept() packets in time order, then detect().
class Acquisition {
 public:
  struct Config {
    Geometry geometry = kEvk4Geometry;  ///< sensor size (px)
    int cell_px = 16;                   ///< cell side (px), 1 … max(width, height)
    TimeUs window_us = 30'000;          ///< sliding window (µs), 1 … 60 s
    /// Longest gap between two events of a pixel for their polarity change to count as a flip
    /// (µs), 1 … window_us. 5 ms covers blink rates down to ~100 Hz.
    TimeUs max_flip_gap_us = 5'000;
    /// Shortest time between two counted flips of a pixel (µs), 0 … window_us: the flips of one
    /// edge burst count once. Must stay below half the blink period of the slowest transmitter
    /// to be acquired, and the window must hold min_flips_per_pixel of these intervals.
    TimeUs min_flip_interval_us = 250;
    /// Flips in the window that make a pixel flicker (≥ 2; 4 is above the 3 a passing bar can give).
    std::uint32_t min_flips_per_pixel = 4;
    /// Flickering 8-neighbours a flickering pixel needs to be supported (0 … 8; 0 keeps hot pixels).
    std::uint32_t min_flickering_neighbours = 2;
    /// Supported flickering pixels a candidate needs (≥ 1). 3 would find LEDs of 4 pixels more
    /// often, but lets the odd triple of pixels where several moving edges cross through.
    std::uint32_t min_pixels = 4;
    /// Compactness a candidate needs: pixels / (π·radius_px²), in [0, 1].
    double min_fill = 0.05;
    double min_score = 3.0;  ///< detection threshold on Detection::score (pixels, ≥ 0)
    /// Events the window can hold (events, ≥ 1); allocated once (16 B each). When full, the oldest
    /// event leaves early (AcquisitionStats::window_overflow).
    std::size_t max_window_events = std::size_t{1} << 19;
    std::size_t max_candidates = 8;  ///< candidates kept by detect() (≥ 1)

    // ---- dense-burst fallback (see the file comment) ----
    bool dense_fallback = true;         ///< used when no flickering candidate is found
    TimeUs dense_window_us = 4'000;     ///< recent events it looks at (µs), 1 … window_us
    std::uint32_t dense_min_events = 150;  ///< events of the densest 3×3-cell block (events, ≥ 1)
    double dense_min_contrast = 20.0;   ///< that block's events / the mean of a 3×3 block (≥ 1)
    TimeUs burst_bin_us = 50;           ///< bin of the block's event-count series (µs), 1 … dense_window_us
    /// Index of dispersion (variance / mean) of that series, times the ON/OFF balance term, a
    /// candidate needs (≥ 0). Steady streams (a moving edge, noise) give ≈ 1 or less.
    double dense_min_dispersion = 3.0;
    /// Largest radius (uniform-disc equivalent of the spread) of the block's recent ON events
    /// (px, > 0): an LED is compact, the leading edge of a bar or a moving object is not.
    double dense_max_radius_px = 12.0;
  };

  /// Validates config (ConfigError naming the field and unit) and allocates everything: about
  /// 24 B per pixel plus 16 B per window event.
  explicit Acquisition(const Config& config);

  /// Adds a packet. Events must be time-sorted, within the packet and across packets (throws
  /// std::out_of_range otherwise). Events older than window_us before the newest leave the window.
  void accept(EventSpan packet);

  /// Finds candidates in the current window; returns the best if its score ≥ min_score.
  [[nodiscard]] std::optional<Detection> detect();

  /// Candidates of the last detect() with score ≥ min_score, best first (at most max_candidates).
  [[nodiscard]] std::span<const Detection> candidates() const noexcept { return candidates_; }
  /// Cells that held a flickering pixel at the last detect(): the work it did.
  [[nodiscard]] std::size_t cells_considered() const noexcept { return cells_considered_; }
  /// Connected groups of such cells evaluated at the last detect().
  [[nodiscard]] std::size_t components_considered() const noexcept { return components_considered_; }
  /// Flickering pixels ignored at the last detect() for lack of flickering neighbours (hot pixels).
  [[nodiscard]] std::size_t isolated_pixels() const noexcept { return isolated_pixels_; }

  /// Empties the window (for re-acquisition); keeps the counters. Time may restart afterwards.
  void reset();

  /// Events in the window now.
  [[nodiscard]] std::size_t window_events() const noexcept { return window_.size(); }
  /// Time span of the window's events (µs; 0 when it holds fewer than two).
  [[nodiscard]] TimeUs window_span_us() const noexcept;
  [[nodiscard]] const AcquisitionStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const Config& config() const noexcept { return config_; }
  [[nodiscard]] const CellGrid& grid() const noexcept { return grid_; }

 private:
  // No member initialisers: the containers value-initialise (zero) them, and a nested type with
  // initialisers is not default-constructible until the enclosing class is complete.
  struct PixelState {
    std::uint32_t last_t;       ///< low 32 bits of the last event's time (µs); differences are modular
    std::uint32_t events;       ///< events in the window
    std::uint32_t on;           ///< ON events in the window
    std::uint32_t flips;        ///< counted flips in the window
    std::uint32_t last_flip_t;  ///< low 32 bits of the last counted flip's time (µs)
    std::uint32_t last_on;      ///< polarity of the last event (1 = ON)
  };
  struct WindowEntry {
    TimeUs t;
    std::uint16_t x;
    std::uint16_t y;
    std::uint8_t flags;  ///< kOn | kFlip
  };
  static constexpr std::uint8_t kOn = 1;
  static constexpr std::uint8_t kFlip = 2;

  void evict_oldest() noexcept;
  void add_flickering(std::uint32_t cell);
  void remove_flickering(std::uint32_t cell) noexcept;
  [[nodiscard]] bool flickers(int x, int y) const noexcept;
  [[nodiscard]] std::optional<Detection> evaluate(std::span<const std::uint32_t> cells);
  [[nodiscard]] std::optional<Detection> detect_dense();
  /// Moves a flicker detection to where the transmitter is now and measures its velocity (see
  /// the file comment, "Moving transmitters").
  void locate_now(Detection& d) const noexcept;

  Config config_;
  CellGrid grid_;
  std::vector<PixelState> pixels_;
  CircularBuffer<WindowEntry> window_;
  std::vector<std::uint32_t> cell_flickering_;   ///< per cell: flickering pixels
  std::vector<std::uint32_t> cell_slot_;         ///< per cell: index in flickering_cells_
  std::vector<std::uint32_t> flickering_cells_;  ///< cells with ≥ 1 flickering pixel
  // detect() scratch, sized at construction.
  std::vector<std::uint32_t> visit_;
  std::uint32_t epoch_ = 0;
  std::vector<std::uint32_t> component_;
  std::vector<Detection> found_;
  std::vector<Detection> candidates_;
  std::vector<std::uint32_t> dense_count_;    ///< per cell: recent events (dense fallback)
  std::vector<std::uint32_t> dense_touched_;  ///< cells with dense_count_ > 0
  std::vector<std::uint32_t> burst_bins_;     ///< the densest block's event-count series
  std::size_t cells_considered_ = 0;
  std::size_t components_considered_ = 0;
  std::size_t isolated_pixels_ = 0;
  TimeUs latest_t_ = std::numeric_limits<TimeUs>::min();
  AcquisitionStats stats_;
};

}  // namespace evlink::estimator
