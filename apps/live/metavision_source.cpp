#include "metavision_source.hpp"

#include <fstream>
#include <sstream>
#include <vector>

#include <metavision/hal/device/device.h>
#include <metavision/hal/device/device_discovery.h>
#include <metavision/hal/facilities/i_events_stream.h>
#include <metavision/hal/facilities/i_geometry.h>
#include <metavision/hal/facilities/i_ll_biases.h>
#include <metavision/hal/facilities/i_roi.h>

#include "evlink/core/error.hpp"
#include "evlink/io/evt3.hpp"

namespace evlink::live {

struct MetavisionSource::Impl {
  std::unique_ptr<Metavision::Device> device;
  Metavision::I_EventsStream* stream = nullptr;
  Geometry geometry{};
  std::unique_ptr<io::Evt3Decoder> decoder;
  std::vector<std::uint16_t> words;  // the current buffer as words (plus a carried odd byte)
  std::vector<Event> events;
  std::vector<TriggerEvent> triggers;
  bool have_carry = false;
  std::uint8_t carry = 0;
};

namespace {

// Prophesee bias files: optional "% " comment lines, then "<value> % <bias_name>" per line; values
// are decimal or 0x-hex (IMX636: offsets from the factory defaults). Loading stops at an empty line.
void apply_biases(Metavision::Device& device, const std::string& path) {
  auto* biases = device.get_facility<Metavision::I_LL_Biases>();
  if (biases == nullptr) throw ConfigError("bias_file", "this camera exposes no biases");
  std::ifstream in(path);
  if (!in) throw ConfigError("bias_file", path + ": cannot open");
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) break;
    if (line.rfind('%', 0) == 0) continue;
    const std::size_t pct = line.find('%');
    if (pct == std::string::npos) {
      throw ConfigError("bias_file", path + ":" + std::to_string(line_no) + ": expected '<value> % <name>'");
    }
    std::string name = line.substr(pct + 1);
    name.erase(0, name.find_first_not_of(" \t"));
    name.erase(name.find_last_not_of(" \t\r") + 1);
    const int value = std::stoi(line.substr(0, pct), nullptr, 0);
    if (!biases->set(name, value)) {
      throw ConfigError("bias_file", path + ":" + std::to_string(line_no) + ": camera refused " + name + " = " +
                                         std::to_string(value));
    }
  }
}

}  // namespace

MetavisionSource::MetavisionSource(const LiveConfig& config) : impl_(std::make_unique<Impl>()) {
  impl_->device = Metavision::DeviceDiscovery::open(config.serial);
  if (!impl_->device) {
    throw IoError(config.serial.empty() ? std::string("no Prophesee camera found")
                                        : "camera " + config.serial + " not found");
  }
  if (auto* g = impl_->device->get_facility<Metavision::I_Geometry>()) {
    impl_->geometry = Geometry{static_cast<std::uint16_t>(g->get_width()), static_cast<std::uint16_t>(g->get_height())};
  }
  impl_->stream = impl_->device->get_facility<Metavision::I_EventsStream>();
  if (impl_->stream == nullptr) throw IoError("camera has no event stream");
  if (!config.bias_file.empty()) apply_biases(*impl_->device, config.bias_file);
  if (config.roi) {
    const auto& r = *config.roi;
    require(r[0] >= 0 && r[1] >= 0 && r[2] > 0 && r[3] > 0 && r[0] + r[2] <= impl_->geometry.width &&
                r[1] + r[3] <= impl_->geometry.height,
            "roi", "must lie inside the sensor array (px)");
    auto* roi = impl_->device->get_facility<Metavision::I_ROI>();
    if (roi == nullptr) throw ConfigError("roi", "this camera has no hardware ROI");
    roi->set_window(Metavision::I_ROI::Window(r[0], r[1], r[2], r[3]));
    roi->enable(true);
  }
  // Live sensor clocks start near 0 at stream start and are not shifted (as OpenEB does for devices).
  impl_->decoder = std::make_unique<io::Evt3Decoder>(impl_->geometry, false);
  impl_->events.resize(1 << 16);
}

MetavisionSource::~MetavisionSource() = default;

Geometry MetavisionSource::geometry() const noexcept { return impl_->geometry; }

const io::DecodeStats& MetavisionSource::stats() const noexcept { return impl_->decoder->stats(); }

void MetavisionSource::run(const LiveSink& sink, const std::atomic<bool>& stop) {
  Impl& s = *impl_;
  s.stream->start();
  while (!stop.load(std::memory_order_relaxed)) {
    if (s.stream->wait_next_buffer() < 0) break;  // error or end of stream
    auto buffer = s.stream->get_latest_raw_data();
    if (!buffer) continue;
    const std::uint8_t* bytes = buffer->data();
    std::size_t n = buffer->size();
    // Buffers normally hold whole 16-bit words; carry a split word over to the next buffer.
    s.words.clear();
    std::size_t i = 0;
    if (s.have_carry && n > 0) {
      s.words.push_back(static_cast<std::uint16_t>(s.carry | (bytes[0] << 8)));
      s.have_carry = false;
      i = 1;
    }
    for (; i + 1 < n; i += 2) s.words.push_back(static_cast<std::uint16_t>(bytes[i] | (bytes[i + 1] << 8)));
    if (i < n) {
      s.carry = bytes[i];
      s.have_carry = true;
    }
    std::span<const std::uint16_t> pending(s.words);
    while (!pending.empty()) {
      std::size_t consumed = 0;
      s.triggers.clear();
      const std::size_t got = s.decoder->decode(pending, s.events, consumed, &s.triggers);
      sink(EventSpan(s.events.data(), got), s.triggers);
      pending = pending.subspan(consumed);
    }
  }
  s.stream->stop();
}

}  // namespace evlink::live
