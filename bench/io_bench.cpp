// RAW codec throughput, items = CD events (reported as items_per_second = events/s).
//
// Decoders run in memory over a real recording, repeated, into a 16 Ki-event output span (the
// size a pipeline stage would use; it stays in L2). The reader benchmark goes through the file
// (page cache) with the default 1 MiB input buffer.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "evlink/io/csv.hpp"
#include "evlink/io/evt2.hpp"
#include "evlink/io/evt21.hpp"
#include "evlink/io/evt3.hpp"
#include "evlink/io/raw.hpp"
#include "evlink/io/raw_header.hpp"
#include "testing/shared_data.hpp"

namespace {

using namespace evlink;
using namespace evlink::io;

constexpr std::size_t kOutEvents = 1 << 14;

std::filesystem::path shared_path(const char* name) {
  return std::filesystem::path(EVLINK_SOURCE_DIR "/../shared/data/prophesee") / name;
}

// Payload words of a RAW file (host order), or nullopt when the file is absent.
template <class W>
std::optional<std::vector<W>> load_words(const char* name) {
  const auto path = shared_path(name);
  if (!std::filesystem::exists(path)) return std::nullopt;
  const std::string data = evlink::testing::read_file(path);
  const RawHeader h =
      parse_raw_header(std::span(reinterpret_cast<const std::uint8_t*>(data.data()), data.size()), path.string());
  std::vector<W> words((data.size() - h.data_offset) / sizeof(W));
  std::memcpy(words.data(), data.data() + h.data_offset, words.size() * sizeof(W));  // x86/aarch64: LE
  return words;
}

template <class Decoder, class W>
std::size_t decode_all(Decoder& d, std::span<const W> words, std::vector<Event>& out) {
  std::size_t events = 0;
  while (!words.empty()) {
    std::size_t consumed = 0;
    events += d.decode(words, out, consumed, nullptr);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    words = words.subspan(consumed);
  }
  return events;
}

std::vector<Event> decode_evt3_file(const char* name) {
  const auto words = load_words<std::uint16_t>(name);
  if (!words) return {};
  Evt3Decoder d(kEvk4Geometry);
  std::vector<Event> out(words->size());
  std::size_t consumed = 0;
  out.resize(d.decode(*words, out, consumed, nullptr));
  return out;
}

template <class Decoder, class W, class Make>
void run_decoder(benchmark::State& state, const std::optional<std::vector<W>>& words, Make make) {
  if (!words) {
    state.SkipWithError("shared/data/prophesee recording not found");
    return;
  }
  std::vector<Event> out(kOutEvents);
  std::int64_t events = 0;
  for (auto _ : state) {
    Decoder d = make();
    events += static_cast<std::int64_t>(decode_all(d, std::span<const W>(*words), out));
  }
  state.SetItemsProcessed(events);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(words->size() * sizeof(W)));
}

void BM_Evt3DecodeVectorized(benchmark::State& state) {
  static const auto words = load_words<std::uint16_t>("expelliarmus_evt3_sample.raw");
  run_decoder<Evt3Decoder>(state, words, [] { return Evt3Decoder(kEvk4Geometry); });
}

void BM_Evt3DecodeSparse(benchmark::State& state) {
  static const auto words = load_words<std::uint16_t>("ecc_evt3_trigger.raw");
  run_decoder<Evt3Decoder>(state, words, [] { return Evt3Decoder(kEvk4Geometry); });
}

void BM_Evt2Decode(benchmark::State& state) {
  static const auto words = load_words<std::uint32_t>("faery_evt2.raw");
  run_decoder<Evt2Decoder>(state, words, [] { return Evt2Decoder(Geometry{640, 480}); });
}

void BM_Evt21Decode(benchmark::State& state) {
  // No EVT 2.1 recording is available: the vectorized EVT3 sample re-encoded (EVK4 byte order).
  static const auto words = []() -> std::optional<std::vector<std::uint64_t>> {
    const std::vector<Event> ev = decode_evt3_file("expelliarmus_evt3_sample.raw");
    if (ev.empty()) return std::nullopt;
    Evt21Encoder enc(Evt21Endianness::kLegacy, kEvk4Geometry);
    enc.encode(ev);
    enc.finish();
    return std::vector<std::uint64_t>(enc.words().begin(), enc.words().end());
  }();
  run_decoder<Evt21Decoder>(state, words, [] { return Evt21Decoder(Evt21Endianness::kLegacy, kEvk4Geometry); });
}

void BM_Evt3Encode(benchmark::State& state) {
  static const std::vector<Event> events = decode_evt3_file("expelliarmus_evt3_sample.raw");
  if (events.empty()) {
    state.SkipWithError("shared/data/prophesee recording not found");
    return;
  }
  std::int64_t words = 0;
  for (auto _ : state) {
    Evt3Encoder enc(kEvk4Geometry);
    for (std::size_t i = 0; i < events.size(); i += kOutEvents) {
      enc.encode(std::span(events).subspan(i, std::min(kOutEvents, events.size() - i)));
      words += static_cast<std::int64_t>(enc.words().size());
      benchmark::DoNotOptimize(enc.words().data());
      enc.clear_words();
    }
    enc.finish();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * events.size()));
  state.SetBytesProcessed(words * 2);
}

void BM_RawReaderEvt3File(benchmark::State& state) {
  const auto path = shared_path("expelliarmus_evt3_sample.raw");
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("shared/data/prophesee recording not found");
    return;
  }
  std::vector<Event> out(kOutEvents);
  std::int64_t events = 0;
  for (auto _ : state) {
    auto reader = open_raw_reader(path);
    while (const std::size_t n = reader->read(out)) {
      events += static_cast<std::int64_t>(n);
      benchmark::DoNotOptimize(out.data());
    }
  }
  state.SetItemsProcessed(events);
}

// CSV x,y,p,t text of the vectorized sample, parsed from memory (the file path adds only I/O).
void BM_CsvRead(benchmark::State& state) {
  static const std::string text = [] {
    const std::vector<Event> events = decode_evt3_file("expelliarmus_evt3_sample.raw");
    std::string t;
    for (const Event& e : events) {
      t += std::to_string(e.x) + ',' + std::to_string(e.y) + ',' + std::to_string(e.p) + ',' + std::to_string(e.t) + '\n';
    }
    return t;
  }();
  if (text.empty()) {
    state.SkipWithError("shared/data/prophesee recording not found");
    return;
  }
  std::vector<Event> out(kOutEvents);
  std::int64_t events = 0;
  for (auto _ : state) {
    auto reader = open_csv_memory_reader(text, "bench.csv");
    while (const std::size_t n = reader->read(out)) {
      events += static_cast<std::int64_t>(n);
      benchmark::DoNotOptimize(out.data());
    }
  }
  state.SetItemsProcessed(events);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(text.size()));
}

BENCHMARK(BM_Evt3DecodeVectorized);
BENCHMARK(BM_Evt3DecodeSparse);
BENCHMARK(BM_Evt2Decode);
BENCHMARK(BM_Evt21Decode);
BENCHMARK(BM_Evt3Encode);
BENCHMARK(BM_RawReaderEvt3File);
BENCHMARK(BM_CsvRead);

}  // namespace

BENCHMARK_MAIN();
