// Reads a recording, recovering what a crash or damage left readable
// (FORMAT.md §6): every block whose checksum holds is kept, damage is
// skipped by scanning for the next valid block, and each problem is
// reported with its byte offset.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "record/recording.hpp"

namespace imulab::record {

struct RecoveryIssue {
  uint64_t offset = 0;   // byte offset in the file where the problem starts
  uint64_t length = 0;   // bytes skipped from there (0: nothing skipped)
  std::string message;   // one line, names the offset
};

struct RecoveryReport {
  std::string file;
  uint64_t file_size = 0;
  uint64_t data_blocks = 0;          // valid sample blocks kept
  bool has_end = false;              // a valid end block was found
  std::vector<RecoveryIssue> issues; // damage, gaps, a missing end block
  std::vector<std::string> notes;    // harmless: unknown block types skipped

  // A clean close and no damage: the file is exactly what was recorded.
  bool complete() const { return has_end && issues.empty(); }
  // One line per issue, "FILE: byte offset N: ...".
  std::string to_string() const;
};

struct BlockInfo {
  uint64_t seq = 0;
  uint64_t offset = 0;   // of the block marker
  uint64_t size = 0;     // framed size
  uint16_t type = 0;
  uint32_t samples = 0;  // sample blocks
};

class RecordingReader {
 public:
  // Errors (naming the file and the byte offset): cannot read, not a
  // recording (magic), another major version, a damaged preamble or header.
  // Damage after the header is not an error: see recovery().
  static Result<RecordingReader> open(const std::string& path);
  // The same from bytes in memory; `name` stands for the file in messages.
  static Result<RecordingReader> parse(std::span<const uint8_t> bytes, const std::string& name);
  // The same, handing every sample to `on_sample` in file order instead of
  // keeping it (samples() stays empty; blocks(), end() and recovery() are
  // as open() gives them). The file is mapped and each stretch read is
  // released as the scan passes it, so the memory a scan takes is about one
  // block's, whatever the file's size: for analyses of long recordings
  // (imulab allan) that keep only what they need of each sample.
  using SampleSink = std::function<void(const SampleRecord&)>;
  static Result<RecordingReader> scan(const std::string& path, const SampleSink& on_sample);

  const Header& header() const { return header_; }
  uint16_t version_major() const { return major_; }
  uint16_t version_minor() const { return minor_; }
  // Every sample of every valid block, in file order.
  const std::vector<SampleRecord>& samples() const { return samples_; }
  std::vector<SampleRecord> samples(SensorId sensor) const;
  // The valid sample blocks, in file order (the header and end block are not listed).
  const std::vector<BlockInfo>& blocks() const { return blocks_; }
  const std::optional<EndSummary>& end() const { return end_; }
  const RecoveryReport& recovery() const { return report_; }

 private:
  RecordingReader() = default;
  // parse() and scan(): with `on_sample` the samples go there, not into
  // samples_; `release(offset)` is told that bytes before `offset` are done.
  static Result<RecordingReader> parse(std::span<const uint8_t> file, const std::string& name,
                                       const SampleSink* on_sample, const std::function<void(uint64_t)>& release);
  Header header_;
  uint16_t major_ = 0, minor_ = 0;
  std::vector<SampleRecord> samples_;
  std::vector<BlockInfo> blocks_;
  std::optional<EndSummary> end_;
  RecoveryReport report_;
};

}  // namespace imulab::record
