// What the CSV and DAT writers share besides their record layout (internal): the atomic output
// file, the rules of close() (flush, publish, then refuse any further use) and the time-order
// and polarity checks both formats make. Triggers are stored by neither (Metavision keeps them
// in a separate file), so write_triggers() only checks that the writer is still open.
#pragma once

#include <filesystem>
#include <span>
#include <string>

#include "atomic_file.hpp"
#include "evlink/core/error.hpp"
#include "evlink/io/event_stream.hpp"

namespace evlink::io::detail {

class EventFileWriter : public EventWriter {
 public:
  void write_triggers(std::span<const TriggerEvent> /*triggers*/) final { check_open(); }

  void close() final {
    check_open();
    flush();
    file_.commit();
    closed_ = true;
  }

 protected:
  /// `format` names the writer in errors ("CSV", "DAT").
  EventFileWriter(const std::filesystem::path& path, const char* format)
      : file_(path), name_(path.string()), format_(format) {}

  /// Writes the buffered records to file_.
  virtual void flush() = 0;

  void check_open() const {
    if (closed_) throw Error(name_ + ": " + format_ + " writer used after close()");
  }
  /// Time must be non-negative and not below the previous event's; `fail(what)` throws the
  /// format's FormatError (by line for CSV, by byte offset for DAT).
  template <class Fail>
  void check_time(const Event& e, Fail fail) const {
    if (e.t < 0) fail("negative time " + std::to_string(e.t) + " us");
    if (e.t < last_t_) {
      fail("time goes backwards: " + std::to_string(e.t) + " us after " + std::to_string(last_t_) + " us");
    }
  }
  template <class Fail>
  static void check_polarity(const Event& e, Fail fail) {
    if (e.p != 0 && e.p != 1) fail("polarity " + std::to_string(e.p) + " is not 0 or 1");
  }

  AtomicFile file_;
  std::string name_;
  TimeUs last_t_ = 0;  // time of the last event written

 private:
  const char* format_;
  bool closed_ = false;
};

}  // namespace evlink::io::detail
