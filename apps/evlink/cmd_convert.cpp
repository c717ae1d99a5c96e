// evlink convert IN OUT: re-encode an event stream. Streams in fixed-size batches (constant
// memory); the output appears only when complete (writers publish atomically).
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "evlink/core/error.hpp"
#include "evlink/fileio/open.hpp"

namespace evlink::cli {

namespace {

struct ConvertOptions {
  std::string in, out, in_format, out_format;
  bool time_shift = false;
  bool quiet = false;
};

void run_convert(const ConvertOptions& opt) {
  io::ReadOptions ro;
  ro.time_shift = opt.time_shift;
  std::optional<io::Format> in_f;
  if (!opt.in_format.empty()) in_f = fileio::parse_format(opt.in_format);
  std::unique_ptr<io::EventReader> reader = fileio::open_reader(opt.in, ro, in_f);
  const io::Format out_f = opt.out_format.empty() ? fileio::format_from_path(opt.out)
                                                  : fileio::parse_format(opt.out_format);
  Geometry g = reader->info().geometry;
  if (!g.known()) g = kEvk4Geometry;  // CSV without a %geometry line: assume an EVK4 array
  std::unique_ptr<io::EventWriter> writer = fileio::open_writer(opt.out, out_f, g);

  std::vector<Event> buf(1 << 16);
  std::vector<TriggerEvent> trig;
  std::uint64_t events = 0, triggers = 0;
  while (const std::size_t n = reader->read(buf, &trig)) {
    // Interleave by time so that writers which encode one time-ordered stream (EVT2/EVT3)
    // see triggers at their place among the events.
    std::size_t done = 0;
    for (const TriggerEvent& tr : trig) {
      std::size_t upto = done;
      while (upto < n && buf[upto].t < tr.t) ++upto;
      writer->write(EventSpan(buf.data() + done, upto - done));
      writer->write_triggers(std::span<const TriggerEvent>(&tr, 1));
      done = upto;
    }
    writer->write(EventSpan(buf.data() + done, n - done));
    events += n;
    triggers += trig.size();
    trig.clear();
  }
  writer->close();
  if (!opt.quiet) {
    std::cout << "wrote " << opt.out << " (" << io::format_name(out_f) << "): " << events << " events, "
              << triggers << " triggers\n";
  }
}

}  // namespace

void add_convert_command(CLI::App& app) {
  auto opt = std::make_shared<ConvertOptions>();
  CLI::App* sub = app.add_subcommand("convert", "Convert an event file to another format");
  sub->add_option("in", opt->in, "input event file")->required();
  sub->add_option("out", opt->out, "output event file (format from the extension)")->required();
  sub->add_option("--format", opt->out_format, "output format: evt3, evt2, evt21, dat, csv");
  sub->add_option("--in-format", opt->in_format, "input format override");
  sub->add_flag("--time-shift", opt->time_shift, "shift times like the Metavision SDK does for files");
  sub->add_flag("-q,--quiet", opt->quiet, "print nothing on success");
  sub->callback([opt] { run_convert(*opt); });
}

}  // namespace evlink::cli
