// The one interface of the scene-driven emulators, and the choice between them.
//
//   SparseEmulator    static background B: exact and sparse (work only where light changes).
//   KeyframeEmulator  moving background B(t) (camera ego-motion): B at key frames, linear in
//                     between, every pixel integrated per key interval; transmitters exact.
//
// make_emulator() picks the sparse emulator unless the source's background moves. Callers that
// only stream events (evlink simulate/run/view, the sim-to-real comparison) use this interface;
// tests and benchmarks that inspect pixel state use the concrete classes.
#pragma once

#include <memory>

#include "evlink/core/event.hpp"
#include "evlink/sim/emulator/config.hpp"
#include "evlink/sim/emulator/irradiance_source.hpp"
#include "evlink/sim/emulator/output_stage.hpp"

namespace evlink::sim::emulator {

class EventEmulator {
 public:
  virtual ~EventEmulator() = default;
  /// Simulates up to t_end_us (a multiple of window_us, ≥ now()), one sink call per window.
  virtual void generate(TimeUs t_end_us, const EventSink& sink) = 0;
  /// End of the simulated time so far (µs).
  [[nodiscard]] virtual TimeUs now() const noexcept = 0;
  [[nodiscard]] virtual const EmulatorStats& stats() const noexcept = 0;
  [[nodiscard]] virtual const EmulatorConfig& config() const noexcept = 0;
};

/// SparseEmulator for a static background, KeyframeEmulator when source.background_dynamic().
/// The source must outlive the emulator. Throws ConfigError on an invalid config.
[[nodiscard]] std::unique_ptr<EventEmulator> make_emulator(const EmulatorConfig& config,
                                                           const IrradianceSource& source);

}  // namespace evlink::sim::emulator
