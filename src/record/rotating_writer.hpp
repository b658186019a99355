// A recording split into parts (FORMAT.md §10): for a recorder that runs
// for days (a Raspberry Pi recording from boot), each part is a complete
// recording of its own — the same header, its own end block — so any part
// reads, exports and replays alone, and the oldest can be deleted to keep an
// SD card from filling. The stream of samples is split, never copied or
// dropped: concatenating the parts' samples in name order gives what one
// unrotated recording of the same session holds.
//
// Names: BASE = DIR/STEM.EXT gives DIR/STEM.NNNNNN.YYYYMMDDTHHMMSSZ.EXT, with
// NNNNNN the part number (from 1, six digits, continuing after the highest
// part already in DIR, so a restarted recorder never collides with or sorts
// before an earlier one) and the UTC time the part was created. The number
// comes first, so the names sort in the order written even on a board
// without a real-time clock whose wall time jumps at boot (a Pi before NTP).
//
// Same threading rule as RecordingWriter: one writer thread owns it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "record/recording.hpp"
#include "record/writer.hpp"

namespace imulab::record {

struct RotationOptions {
  // A part ends at the first block boundary at or past this many bytes (its
  // header included): at most one block (256 samples, ~16 KB) larger. 0 = no
  // size limit.
  uint64_t max_part_bytes = 0;
  // A part ends at the first sample at or past each multiple of this much
  // sample time after the first part's first sample (so parts cover regular
  // intervals of the sample clock). 0 = no time limit.
  Nanos max_part_span{0};
  // Retention, applied after each new part is created, to every part of
  // BASE in DIR (earlier runs' too), oldest (lowest number) first, never the
  // part being written. 0 = unlimited.
  uint64_t keep_parts = 0;  // at most this many parts, the current one included
  // The parts total at most this many bytes, counting the current one at its
  // full max_part_bytes (or its present size without a size limit).
  uint64_t keep_bytes = 0;

  bool rotates() const { return max_part_bytes > 0 || max_part_span.count() > 0; }
};

// One part of BASE found on disk.
struct PartFile {
  std::string path;
  uint64_t number = 0;
  uint64_t bytes = 0;
};

// DIR/STEM.NNNNNN.YYYYMMDDTHHMMSSZ.EXT for BASE = DIR/STEM.EXT (EXT may be empty).
std::string part_path(const std::string& base, uint64_t number, int64_t utc_ns);
// Every part of BASE in its directory, by number. A missing directory is an
// error naming it.
Result<std::vector<PartFile>> list_parts(const std::string& base);

class RotatingWriter {
 public:
  // What the writer did, for the caller to report: a part started (its
  // path), a part deleted by retention (its path), a deletion that failed.
  struct Event {
    enum class Kind { Started, Deleted, DeleteFailed } kind;
    std::string path;
    std::string detail;  // the error, for DeleteFailed
  };
  using Events = std::function<void(const Event&)>;
  // Wall time (CLOCK_REALTIME ns) for the part names; injectable for tests.
  using UtcNow = std::function<int64_t()>;

  // Creates the first part at once (so an unusable directory fails now).
  // Each part's header is `header` with extra pairs rotation_part (its
  // number) and rotation_previous (the previous part's file name, "" for the
  // first of this run) appended.
  static Result<std::unique_ptr<RotatingWriter>> create(const std::string& base, const Header& header,
                                                        RotationOptions rotation, WriterOptions options = {},
                                                        Events events = {}, UtcNow utc_now = {});
  RotatingWriter(const RotatingWriter&) = delete;
  RotatingWriter& operator=(const RotatingWriter&) = delete;
  ~RotatingWriter() = default;  // the current part's writer flushes, no end block (reads as cut)

  // Starts the next part first when the current one is full (size or time).
  Status append(const SampleRecord& sample);
  Status flush();
  // Closes the current part (end block).
  Status close();

  const std::string& current_path() const { return current_->path(); }
  // This run's parts, in order (deleted ones included).
  const std::vector<std::string>& parts() const { return parts_; }
  uint64_t samples_appended() const { return samples_; }

 private:
  RotatingWriter(std::string base, Header header, RotationOptions rotation, WriterOptions options, Events events,
                 UtcNow utc_now)
      : base_(std::move(base)),
        header_(std::move(header)),
        rotation_(rotation),
        options_(options),
        events_(std::move(events)),
        utc_now_(std::move(utc_now)) {}
  Status start_part(uint64_t number);
  Status rotate();
  void apply_retention();

  std::string base_;
  Header header_;
  RotationOptions rotation_;
  WriterOptions options_;
  Events events_;
  UtcNow utc_now_;
  std::unique_ptr<RecordingWriter> current_;
  uint64_t number_ = 0;
  uint64_t part_samples_ = 0;
  std::optional<Nanos> boundary_;  // the sample time at which the current part ends
  std::vector<std::string> parts_;
  uint64_t samples_ = 0;
};

}  // namespace imulab::record
