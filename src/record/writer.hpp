// Append-only, crash-safe recording writer (FORMAT.md). Samples are batched
// into blocks; a block goes to the file with write(2) when it is full (count
// or time span) or on flush(), and is then made durable with fdatasync(2).
// Bytes once written are never rewritten, so a later failure (disk full,
// file size limit, SIGKILL, power loss) cannot damage what was flushed.
//
// Not for the periodic path: append() encodes and may do I/O. The runtime's
// writer thread calls it with samples taken from the ring.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "record/codec.hpp"
#include "record/recording.hpp"

namespace imulab::record {

struct WriterOptions {
  // A block is complete at this many samples...
  uint32_t max_samples_per_block = 256;
  // ... or when a sample is this much later (sample time) than the block's
  // first one, so a slow sensor alone still reaches the disk every T.
  Nanos max_block_span = Nanos(500'000'000);
  // fdatasync after every complete block (true) or only on flush()/close().
  bool sync_each_block = true;
  // Replace an existing file; by default create() refuses to (O_EXCL).
  bool overwrite = false;
};

class RecordingWriter {
 public:
  // Creates the file, writes the preamble and the header block and makes
  // them durable (fdatasync of the file, fsync of its directory).
  static Result<std::unique_ptr<RecordingWriter>> create(const std::string& path, const Header& header,
                                                         WriterOptions options = {});
  // Without close(): the pending samples are flushed, no end block is
  // written (the file reads as cut), errors are dropped.
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  // Adds one sample; writes the block when it becomes full. An invalid
  // sample (see validate) is refused. On an I/O error the sealed block is
  // kept and written first by the next append/flush (the sample that
  // completed it is in it; a sample refused with an error is not).
  Status append(const SampleRecord& sample);
  // Writes the pending block (if any) and fdatasyncs. When it returns ok,
  // every sample appended so far survives a crash.
  Status flush();
  // flush(), the end block, fdatasync, close(2). Idempotent.
  Status close();

  const std::string& path() const { return path_; }
  // Data blocks written and synced: blocks 1..durable_blocks() are on disk.
  uint64_t durable_blocks() const { return durable_blocks_; }
  // Data blocks written (synced or not).
  uint64_t written_blocks() const { return summary_.data_blocks; }
  // Samples taken by append() (written, pending, or in a block awaiting a retry).
  uint64_t samples_appended() const { return summary_.samples_total; }
  uint64_t durable_bytes() const { return durable_size_; }
  // Bytes in the file: preamble, header and every block written (synced or not).
  uint64_t written_bytes() const { return written_size_; }
  bool closed() const { return fd_ < 0; }

 private:
  RecordingWriter(std::string path, int fd, WriterOptions options);
  Status seal_batch();
  Status write_sealed();
  Status sync();
  Error io_error(const std::string& what, int err) const;

  std::string path_;
  int fd_ = -1;
  WriterOptions options_;
  codec::SampleBatchEncoder batch_;
  Nanos batch_first_t_{0};
  std::vector<uint8_t> sealed_;   // a framed block waiting to be written
  uint64_t next_seq_ = 1;         // 0 is the header block
  uint64_t written_size_ = 0;     // bytes in the file, all complete blocks
  uint64_t durable_size_ = 0;     // ... of which fdatasync has returned
  uint64_t durable_blocks_ = 0;
  uint64_t unsynced_blocks_ = 0;
  bool sync_failed_ = false;      // sticky: see sync()
  // Samples counted at append(), data_blocks at write: equal to what the
  // file holds once flush() has returned ok, which close() requires.
  EndSummary summary_;
};

}  // namespace imulab::record
