// Acquisition of a blinking transmitter (research/algorithms.md §3 flicker index, §3.1 item 1).
// See acquisition.hpp for the model.
#include "evlink/estimator/acquisition.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "evlink/core/error.hpp"

namespace evlink::estimator {

namespace {

constexpr TimeUs kMaxWindowUs = 60'000'000;  // keeps every in-window gap far below 2^32 µs
constexpr std::size_t kMaxWindowEvents = std::size_t{1} << 28;

const Acquisition::Config& validated(const Acquisition::Config& c) {
  require(c.window_us >= 1 && c.window_us <= kMaxWindowUs, "window_us", "must be in [1, 60'000'000] (µs)");
  require(c.max_flip_gap_us >= 1 && c.max_flip_gap_us <= c.window_us, "max_flip_gap_us",
          "must be in [1, window_us] (µs)");
  require(c.min_flip_interval_us >= 0 && c.min_flip_interval_us <= c.window_us, "min_flip_interval_us",
          "must be in [0, window_us] (µs)");
  require(c.min_flips_per_pixel >= 2, "min_flips_per_pixel", "must be at least 2 (flips per pixel per window)");
  require(c.min_flickering_neighbours <= 8, "min_flickering_neighbours", "must be in [0, 8] (pixels)");
  require(c.min_pixels >= 1, "min_pixels", "must be at least 1 (pixels)");
  require(std::isfinite(c.min_fill) && c.min_fill >= 0.0 && c.min_fill <= 1.0, "min_fill",
          "must be in [0, 1] (fraction of the disc area)");
  require(std::isfinite(c.min_score) && c.min_score >= 0.0, "min_score", "must be finite and >= 0 (pixels)");
  require(c.max_window_events >= 1 && c.max_window_events <= kMaxWindowEvents, "max_window_events",
          "must be in [1, 2^28] (events)");
  require(c.max_candidates >= 1, "max_candidates", "must be at least 1 (candidates)");
  require(c.dense_window_us >= 1 && c.dense_window_us <= c.window_us, "dense_window_us",
          "must be in [1, window_us] (µs)");
  require(c.dense_min_events >= 1, "dense_min_events", "must be at least 1 (events)");
  require(std::isfinite(c.dense_min_contrast) && c.dense_min_contrast >= 1.0, "dense_min_contrast",
          "must be finite and >= 1 (ratio)");
  require(c.burst_bin_us >= 1 && c.burst_bin_us <= c.dense_window_us, "burst_bin_us",
          "must be in [1, dense_window_us] (µs)");
  require(std::isfinite(c.dense_max_radius_px) && c.dense_max_radius_px > 0.0, "dense_max_radius_px",
          "must be finite and > 0 (px)");
  require(std::isfinite(c.dense_min_dispersion) && c.dense_min_dispersion >= 0.0, "dense_min_dispersion",
          "must be finite and >= 0 (dimensionless)");
  return c;
}

}  // namespace

Acquisition::Acquisition(const Config& config)
    : config_(validated(config)),
      grid_(config.geometry, config.cell_px, 1),
      pixels_(static_cast<std::size_t>(config.geometry.width) * config.geometry.height),
      window_(config.max_window_events, OverflowPolicy::kRejectNewest) {
  const std::size_t cells = grid_.cell_count();
  cell_flickering_.assign(cells, 0);
  cell_slot_.assign(cells, 0);
  flickering_cells_.reserve(cells);
  visit_.assign(cells, 0);
  component_.reserve(cells);
  found_.reserve(cells);
  candidates_.reserve(config_.max_candidates);
  dense_count_.assign(cells, 0);
  dense_touched_.reserve(cells);
  burst_bins_.assign(static_cast<std::size_t>(config_.dense_window_us / config_.burst_bin_us + 1), 0);
}

void Acquisition::accept(EventSpan packet) {
  if (packet.empty()) return;
  if (!is_time_sorted(packet) || packet.front().t < latest_t_) {
    throw std::out_of_range("Acquisition::accept: events must be time-sorted within and across packets");
  }
  stats_.events_in += packet.size();
  const Geometry g = config_.geometry;
  const auto gap = static_cast<std::uint32_t>(config_.max_flip_gap_us);
  const auto interval = static_cast<std::uint32_t>(config_.min_flip_interval_us);
  const std::uint32_t k = config_.min_flips_per_pixel;
  for (const Event& e : packet) {
    if (e.x >= g.width || e.y >= g.height) {
      ++stats_.out_of_bounds;
      continue;
    }
    // The window holds events with t in (now - window_us, now].
    while (!window_.empty() && window_.front().t <= e.t - config_.window_us) evict_oldest();
    if (window_.full()) {
      evict_oldest();
      ++stats_.window_overflow;
    }
    PixelState& px = pixels_[static_cast<std::size_t>(e.y) * g.width + e.x];
    const std::uint32_t on = e.p != 0 ? 1 : 0;
    const auto t32 = static_cast<std::uint32_t>(e.t);
    std::uint8_t flags = on != 0 ? kOn : 0;
    // events > 0 (flips > 0) means the pixel's last event (last counted flip) is still in the
    // window, so the modular difference of the low 32 bits is the true gap (window_us < 2^32 µs).
    if (px.events > 0 && px.last_on != on && t32 - px.last_t <= gap &&
        (px.flips == 0 || t32 - px.last_flip_t >= interval)) {
      flags |= kFlip;
      px.last_flip_t = t32;
      if (++px.flips == k) add_flickering(grid_.cell_of(e.x, e.y));
    }
    ++px.events;
    px.on += on;
    px.last_on = on;
    px.last_t = t32;
    window_.push_back(WindowEntry{e.t, e.x, e.y, flags});
  }
  latest_t_ = packet.back().t;
}

void Acquisition::evict_oldest() noexcept {
  const WindowEntry w = window_.front();
  window_.pop_front(1);
  PixelState& px = pixels_[static_cast<std::size_t>(w.y) * config_.geometry.width + w.x];
  --px.events;
  if ((w.flags & kOn) != 0) --px.on;
  if ((w.flags & kFlip) != 0 && px.flips-- == config_.min_flips_per_pixel) {
    remove_flickering(grid_.cell_of(w.x, w.y));
  }
}

void Acquisition::add_flickering(std::uint32_t cell) {
  if (cell_flickering_[cell]++ == 0) {
    cell_slot_[cell] = static_cast<std::uint32_t>(flickering_cells_.size());
    flickering_cells_.push_back(cell);  // reserved for every cell: never reallocates
  }
}

void Acquisition::remove_flickering(std::uint32_t cell) noexcept {
  if (--cell_flickering_[cell] == 0) {
    // Swap-remove keeps the set dense, so detect() visits only the cells that matter.
    const std::uint32_t slot = cell_slot_[cell];
    const std::uint32_t last = flickering_cells_.back();
    flickering_cells_[slot] = last;
    cell_slot_[last] = slot;
    flickering_cells_.pop_back();
  }
}

bool Acquisition::flickers(int x, int y) const noexcept {
  const Geometry g = config_.geometry;
  if (x < 0 || y < 0 || x >= g.width || y >= g.height) return false;
  return pixels_[static_cast<std::size_t>(y) * g.width + static_cast<std::size_t>(x)].flips >=
         config_.min_flips_per_pixel;
}

std::optional<Detection> Acquisition::evaluate(std::span<const std::uint32_t> cells) {
  const Geometry g = config_.geometry;
  const int cell = grid_.cell_px();
  double n = 0.0;
  double sx = 0.0;
  double sy = 0.0;
  double sxx = 0.0;
  double syy = 0.0;
  std::uint64_t on = 0;
  std::uint64_t events = 0;
  for (const std::uint32_t c : cells) {
    const int x0 = grid_.col_of(c) * cell;
    const int y0 = grid_.row_of(c) * cell;
    const int x1 = std::min(x0 + cell, static_cast<int>(g.width));
    const int y1 = std::min(y0 + cell, static_cast<int>(g.height));
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        if (!flickers(x, y)) continue;
        const int neighbours = int{flickers(x - 1, y - 1)} + int{flickers(x, y - 1)} + int{flickers(x + 1, y - 1)} +
                               int{flickers(x - 1, y)} + int{flickers(x + 1, y)} + int{flickers(x - 1, y + 1)} +
                               int{flickers(x, y + 1)} + int{flickers(x + 1, y + 1)};
        if (neighbours < static_cast<int>(config_.min_flickering_neighbours)) {
          ++isolated_pixels_;
          continue;
        }
        const PixelState& px = pixels_[static_cast<std::size_t>(y) * g.width + static_cast<std::size_t>(x)];
        n += 1.0;
        sx += x;
        sy += y;
        sxx += static_cast<double>(x) * x;
        syy += static_cast<double>(y) * y;
        on += px.on;
        events += px.events;
      }
    }
  }
  if (n < config_.min_pixels) return std::nullopt;
  Detection d;
  d.x = sx / n;
  d.y = sy / n;
  const double var = std::max(0.0, sxx / n - d.x * d.x) + std::max(0.0, syy / n - d.y * d.y);
  d.radius_px = std::max(0.5, std::sqrt(2.0 * var));
  d.fill = std::min(1.0, n / (std::numbers::pi * d.radius_px * d.radius_px));
  if (d.fill < config_.min_fill) return std::nullopt;
  const std::uint64_t off = events - on;
  const double balance = 2.0 * static_cast<double>(std::min(on, off)) / static_cast<double>(events);
  d.score = n * balance;
  d.on_off_ratio =
      off == 0 ? std::numeric_limits<double>::infinity() : static_cast<double>(on) / static_cast<double>(off);
  d.pixels = static_cast<std::uint32_t>(n);
  d.events = static_cast<std::uint32_t>(std::min<std::uint64_t>(events, std::numeric_limits<std::uint32_t>::max()));
  return d;
}

std::optional<Detection> Acquisition::detect() {
  candidates_.clear();
  found_.clear();
  cells_considered_ = flickering_cells_.size();
  components_considered_ = 0;
  isolated_pixels_ = 0;
  if (++epoch_ == 0) {  // stamp wrapped: forget all old stamps once every 2^32 calls
    std::fill(visit_.begin(), visit_.end(), 0);
    epoch_ = 1;
  }
  const auto offsets = grid_.neighbour_offsets();
  for (const std::uint32_t seed : flickering_cells_) {
    if (visit_[seed] == epoch_) continue;
    // Breadth-first over 8-connected flickering cells; component_ doubles as the queue.
    component_.clear();
    component_.push_back(seed);
    visit_[seed] = epoch_;
    for (std::size_t head = 0; head < component_.size(); ++head) {
      const std::uint32_t c = component_[head];
      for (const std::int32_t off : offsets) {
        const auto nb = static_cast<std::uint32_t>(static_cast<std::int64_t>(c) + off);
        if (visit_[nb] == epoch_ || cell_flickering_[nb] == 0) continue;  // padding cells hold 0
        visit_[nb] = epoch_;
        component_.push_back(nb);
      }
    }
    ++components_considered_;
    if (const auto d = evaluate(component_); d && d->score >= config_.min_score) found_.push_back(*d);
  }
  const auto better = [](const Detection& a, const Detection& b) {
    return a.score != b.score ? a.score > b.score : a.pixels > b.pixels;
  };
  const std::size_t keep = std::min(found_.size(), config_.max_candidates);
  std::partial_sort(found_.begin(), found_.begin() + static_cast<std::ptrdiff_t>(keep), found_.end(), better);
  candidates_.assign(found_.begin(), found_.begin() + static_cast<std::ptrdiff_t>(keep));
  for (Detection& d : candidates_) locate_now(d);
  if (candidates_.empty() && config_.dense_fallback) {
    if (const std::optional<Detection> d = detect_dense()) candidates_.push_back(*d);
  }
  if (candidates_.empty()) return std::nullopt;
  return candidates_.front();
}

void Acquisition::locate_now(Detection& d) const noexcept {
  if (window_.empty()) return;
  const TimeUs t_from = window_.back().t - config_.dense_window_us;
  std::size_t first = window_.size();
  while (first > 0 && window_[first - 1].t > t_from) --first;
  const double r = std::max(2.0 * d.radius_px, 8.0);
  // Centroid and mean time of the first and the last quarter (by count) of the recent ON events
  // within r of (cx, cy); false when a quarter would hold fewer than 8.
  struct Quarters {
    double ex = 0, ey = 0, et = 0, lx = 0, ly = 0, lt = 0;
  };
  const auto quarters = [&](double cx, double cy, Quarters& out) {
    const auto near = [&](const WindowEntry& w) {
      const double dx = static_cast<double>(w.x) - cx;
      const double dy = static_cast<double>(w.y) - cy;
      return (w.flags & kOn) != 0 && dx * dx + dy * dy <= r * r;
    };
    std::size_t n = 0;
    for (std::size_t i = first; i < window_.size(); ++i) n += near(window_[i]) ? 1 : 0;
    const std::size_t quarter = n / 4;
    if (quarter < 8) return false;
    out = Quarters{};
    std::size_t k = 0;
    for (std::size_t i = first; i < window_.size(); ++i) {
      const WindowEntry& w = window_[i];
      if (!near(w)) continue;
      const double t = static_cast<double>(w.t - t_from);
      if (k < quarter) {
        out.ex += w.x;
        out.ey += w.y;
        out.et += t;
      } else if (k >= n - quarter) {
        out.lx += w.x;
        out.ly += w.y;
        out.lt += t;
      }
      ++k;
    }
    const double q = static_cast<double>(quarter);
    for (double* v : {&out.ex, &out.ey, &out.et, &out.lx, &out.ly, &out.lt}) *v /= q;
    return true;
  };
  Quarters start;
  if (!quarters(d.x, d.y, start)) return;
  // Mean shift towards the latest events: a disc of radius r moves at most r per step, and the
  // LED may be further ahead of the path's centroid than that.
  Quarters now = start;
  for (int step = 0; step < 6; ++step) {
    Quarters next;
    if (!quarters(now.lx, now.ly, next)) break;
    const double moved = std::hypot(next.lx - now.lx, next.ly - now.ly);
    now = next;
    if (moved < 0.5) break;
  }
  const double dt_s = (now.lt - start.et) * 1e-6;
  if (!(dt_s * 1e6 > 0.1 * static_cast<double>(config_.dense_window_us))) return;
  d.x = now.lx;
  d.y = now.ly;
  d.vx = (now.lx - start.ex) / dt_s;
  d.vy = (now.ly - start.ey) / dt_s;
}

std::optional<Detection> Acquisition::detect_dense() {
  if (window_.empty()) return std::nullopt;
  const TimeUs t_now = window_.back().t;
  const TimeUs t_from = t_now - config_.dense_window_us;  // events with t in (t_from, t_now]
  std::size_t first = window_.size();
  while (first > 0 && window_[first - 1].t > t_from) --first;
  const std::size_t n_recent = window_.size() - first;
  if (n_recent < config_.dense_min_events) return std::nullopt;

  dense_touched_.clear();
  for (std::size_t i = first; i < window_.size(); ++i) {
    const std::uint32_t c = grid_.cell_of(window_[i].x, window_[i].y);
    if (dense_count_[c]++ == 0) dense_touched_.push_back(c);
  }
  const auto offsets = grid_.neighbour_offsets();  // pad 1: the 3×3 block, itself first
  std::uint32_t best_cell = 0;
  std::uint64_t best = 0;
  for (const std::uint32_t c : dense_touched_) {
    std::uint64_t sum = 0;
    for (const std::int32_t off : offsets) {
      sum += dense_count_[static_cast<std::uint32_t>(static_cast<std::int64_t>(c) + off)];
    }
    if (sum > best) {
      best = sum;
      best_cell = c;
    }
  }
  for (const std::uint32_t c : dense_touched_) dense_count_[c] = 0;

  const double real_cells = static_cast<double>(grid_.cols()) * grid_.rows();
  const double mean_block = static_cast<double>(n_recent) * 9.0 / real_cells;
  if (best < config_.dense_min_events || static_cast<double>(best) < config_.dense_min_contrast * mean_block) {
    return std::nullopt;
  }

  // The block's events: bin counts, polarity balance and centroids of the first / last quarter.
  const int cell = grid_.cell_px();
  const int x0 = (grid_.col_of(best_cell) - 1) * cell;
  const int y0 = (grid_.row_of(best_cell) - 1) * cell;
  const int x1 = x0 + 3 * cell;
  const int y1 = y0 + 3 * cell;
  std::fill(burst_bins_.begin(), burst_bins_.end(), 0);
  const TimeUs quarter = std::max<TimeUs>(1, config_.dense_window_us / 4);
  std::uint64_t on = 0, total = 0;
  double n_early = 0, ex = 0, ey = 0;
  double n_late = 0, lx = 0, ly = 0, lxx = 0, lyy = 0;
  double t_early = 0, t_late = 0;
  for (std::size_t i = first; i < window_.size(); ++i) {
    const WindowEntry& w = window_[i];
    if (w.x < x0 || w.x >= x1 || w.y < y0 || w.y >= y1) continue;
    ++total;
    if ((w.flags & kOn) != 0) ++on;
    const auto bin = static_cast<std::size_t>((w.t - t_from - 1) / config_.burst_bin_us);
    ++burst_bins_[std::min(bin, burst_bins_.size() - 1)];
    const double t = static_cast<double>(w.t - t_from);
    if (w.t <= t_from + quarter && (w.flags & kOn) != 0) {
      n_early += 1;
      ex += w.x;
      ey += w.y;
      t_early += t;
    }
    if (w.t > t_now - quarter && (w.flags & kOn) != 0) {
      n_late += 1;
      lx += w.x;
      ly += w.y;
      lxx += static_cast<double>(w.x) * w.x;
      lyy += static_cast<double>(w.y) * w.y;
      t_late += t;
    }
  }
  if (total < config_.dense_min_events || n_late < 8) return std::nullopt;
  // The series covers only the span the window really holds (a young window is shorter).
  const TimeUs span = std::min<TimeUs>(config_.dense_window_us, t_now - window_.front().t + 1);
  const std::size_t bins = std::max<std::size_t>(
      2, std::min(burst_bins_.size(), static_cast<std::size_t>(span / config_.burst_bin_us)));
  double mean = 0, m2 = 0;
  for (std::size_t b = burst_bins_.size() - bins; b < burst_bins_.size(); ++b) {
    mean += burst_bins_[b];
    m2 += static_cast<double>(burst_bins_[b]) * burst_bins_[b];
  }
  mean /= static_cast<double>(bins);
  const double var = std::max(0.0, m2 / static_cast<double>(bins) - mean * mean);
  const double dispersion = mean > 0 ? var / mean : 0.0;
  const std::uint64_t off = total - on;
  const double balance = 0.5 + static_cast<double>(std::min(on, off)) / static_cast<double>(total);
  if (dispersion * balance < config_.dense_min_dispersion) return std::nullopt;

  Detection d;
  d.dense = true;
  d.x = lx / n_late;
  d.y = ly / n_late;
  const double v = std::max(0.0, lxx / n_late - d.x * d.x) + std::max(0.0, lyy / n_late - d.y * d.y);
  d.radius_px = std::max(0.5, std::sqrt(2.0 * v));
  if (d.radius_px > config_.dense_max_radius_px) return std::nullopt;  // an edge or a bar, not an LED
  if (n_early >= 8) {
    const double dt_s = (t_late / n_late - t_early / n_early) * 1e-6;
    if (dt_s > 0) {
      d.vx = (d.x - ex / n_early) / dt_s;
      d.vy = (d.y - ey / n_early) / dt_s;
    }
  }
  d.score = dispersion * balance;
  d.on_off_ratio =
      off == 0 ? std::numeric_limits<double>::infinity() : static_cast<double>(on) / static_cast<double>(off);
  d.events = static_cast<std::uint32_t>(std::min<std::uint64_t>(total, std::numeric_limits<std::uint32_t>::max()));
  return d;
}

void Acquisition::reset() {
  while (!window_.empty()) evict_oldest();
  candidates_.clear();
  latest_t_ = std::numeric_limits<TimeUs>::min();
}

TimeUs Acquisition::window_span_us() const noexcept {
  return window_.size() < 2 ? 0 : window_.back().t - window_.front().t;
}

}  // namespace evlink::estimator
