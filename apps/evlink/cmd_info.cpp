// evlink info FILE [--json]: format, geometry, event and trigger counts, time range, event rate,
// and the decoder's counted recoveries. Streams the file (constant memory).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <iostream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "evlink/fileio/open.hpp"
#include "json.hpp"

namespace evlink::cli {

namespace {

struct InfoOptions {
  std::string path;
  std::string format;
  bool json = false;
  bool time_shift = false;
};

struct InfoSummary {
  std::uint64_t events = 0, on = 0, triggers = 0;
  TimeUs t_first = 0, t_last = 0;
  std::uint16_t max_x = 0, max_y = 0;
};

void run_info(const InfoOptions& opt) {
  io::ReadOptions ro;
  ro.time_shift = opt.time_shift;
  std::optional<io::Format> f;
  if (!opt.format.empty()) f = fileio::parse_format(opt.format);
  std::unique_ptr<io::EventReader> reader = fileio::open_reader(opt.path, ro, f);

  InfoSummary s;
  std::vector<Event> buf(1 << 16);
  std::vector<TriggerEvent> trig;
  while (const std::size_t n = reader->read(buf, &trig)) {
    if (s.events == 0) s.t_first = buf[0].t;
    for (std::size_t i = 0; i < n; ++i) {
      s.on += static_cast<std::uint64_t>(buf[i].p != 0);
      s.max_x = std::max(s.max_x, buf[i].x);
      s.max_y = std::max(s.max_y, buf[i].y);
    }
    s.t_last = buf[n - 1].t;
    s.events += n;
    s.triggers += trig.size();
    trig.clear();
  }
  const io::StreamInfo& info = reader->info();
  const io::DecodeStats& st = reader->stats();
  const double duration_s = s.events > 1 ? static_cast<double>(s.t_last - s.t_first) * 1e-6 : 0.0;
  const double rate = duration_s > 0 ? static_cast<double>(s.events) / duration_s : 0.0;

  if (opt.json) {
    JsonWriter j;
    j.begin_object();
    j.field("file", opt.path).field("format", io::format_name(info.format));
    j.key("geometry").begin_object().field("width", unsigned{info.geometry.width})
        .field("height", unsigned{info.geometry.height}).end_object();
    j.field("events", s.events).field("on_events", s.on).field("off_events", s.events - s.on);
    j.field("triggers", s.triggers);
    j.field("t_first_us", s.t_first).field("t_last_us", s.t_last);
    j.field("duration_s", duration_s).field("event_rate_ev_s", rate);
    j.field("max_x", unsigned{s.max_x}).field("max_y", unsigned{s.max_y});
    j.key("recoveries").begin_object()
        .field("words", st.words)
        .field("words_before_time_base", st.words_before_time_base)
        .field("out_of_bounds", st.out_of_bounds)
        .field("reserved_words", st.reserved_words)
        .field("orphan_vectors", st.orphan_vectors)
        .field("time_backwards", st.time_backwards)
        .field("time_wraps", st.time_wraps)
        .field("others_words", st.others_words)
        .field("trailing_bytes", st.trailing_bytes)
        .field("erc_in_count", st.erc_in_count)
        .field("erc_out_count", st.erc_out_count)
        .end_object();
    j.key("header").begin_object();
    for (const auto& [k, v] : info.header) j.field(k, v);
    j.end_object();
    j.end_object();
    std::cout << j.str() << '\n';
    return;
  }
  std::cout << "file        " << opt.path << '\n'
            << "format      " << io::format_name(info.format) << '\n'
            << "geometry    " << info.geometry.width << 'x' << info.geometry.height << '\n'
            << "events      " << s.events << " (ON " << s.on << ", OFF " << (s.events - s.on) << ")\n"
            << "triggers    " << s.triggers << '\n'
            << "time        " << s.t_first << " .. " << s.t_last << " us (" << duration_s << " s)\n"
            << "event rate  " << rate / 1e6 << " Mev/s\n";
  if (st.out_of_bounds + st.reserved_words + st.orphan_vectors + st.time_backwards + st.trailing_bytes > 0) {
    std::cout << "recovered   out_of_bounds " << st.out_of_bounds << ", reserved words " << st.reserved_words
              << ", orphan vectors " << st.orphan_vectors << ", time backwards " << st.time_backwards
              << ", trailing bytes " << st.trailing_bytes << '\n';
  }
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto opt = std::make_shared<InfoOptions>();
  CLI::App* sub = app.add_subcommand("info", "Summarise an event file (format, geometry, counts, time range, rate)");
  sub->add_option("file", opt->path, "event file (.raw, .dat, .csv, .hdf5)")->required();
  sub->add_option("--format", opt->format, "override the format: evt3, evt2, evt21, dat, csv, hdf5");
  sub->add_flag("--json", opt->json, "print one JSON object");
  sub->add_flag("--time-shift", opt->time_shift, "shift times like the Metavision SDK does for files");
  sub->callback([opt] { run_info(*opt); });
}

}  // namespace evlink::cli
