#include "record/reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "record/codec.hpp"

namespace imulab::record {
namespace {

using codec::BlockParse;
using codec::BlockStatus;

std::string hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08X", v);
  return buf;
}

std::string hex_bytes(std::span<const uint8_t> b) {
  std::string s;
  for (uint8_t x : b) {
    char buf[4];
    std::snprintf(buf, sizeof buf, "%s%02X", s.empty() ? "" : " ", x);
    s += buf;
  }
  return s;
}

std::string at(uint64_t offset) { return "byte offset " + std::to_string(offset); }

// Why no valid block starts at `offset`, in one line naming the offset.
std::string describe(const BlockParse& r, uint64_t offset, uint64_t file_size) {
  const std::string where = "block at " + at(offset);
  switch (r.status) {
    case BlockStatus::Ok: return where + " is valid";
    case BlockStatus::NoMarker: return "no block marker at " + at(offset);
    case BlockStatus::ShortHeader:
      return where + " is cut in its " + std::to_string(codec::kBlockHeaderSize) + "-byte frame header (the file ends at " +
             at(file_size) + ")";
    case BlockStatus::BadLength:
      return where + " has a damaged length (" + std::to_string(r.length) + " payload bytes, over the 16 MiB limit)";
    case BlockStatus::Truncated:
      return where + " is cut: it needs " + std::to_string(codec::kBlockOverhead + r.length) + " bytes, " +
             std::to_string(file_size - offset) + " are present (the file ends at " + at(file_size) + ")";
    case BlockStatus::BadCrc:
      return where + " fails its CRC-32 (stored " + hex32(r.stored_crc) + ", computed " + hex32(r.computed_crc) + ")";
  }
  return where + ": unknown problem";
}

Error file_error(ErrorKind kind, const std::string& name, std::string message, int err = 0) {
  return make_error(kind, std::move(message), err).with_device(name);
}

}  // namespace

std::string RecoveryReport::to_string() const {
  std::string s;
  for (const RecoveryIssue& i : issues) s += file + ": " + i.message + "\n";
  for (const std::string& n : notes) s += file + ": note: " + n + "\n";
  return s;
}

std::vector<SampleRecord> RecordingReader::samples(SensorId sensor) const {
  std::vector<SampleRecord> out;
  for (const SampleRecord& s : samples_)
    if (s.sensor == sensor) out.push_back(s);
  return out;
}

namespace {

// The file opened for reading, and its size.
struct OpenFile {
  int fd = -1;
  size_t size = 0;
};
Result<OpenFile> open_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return file_error(ErrorKind::Io, path, "cannot open", errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return file_error(ErrorKind::Io, path, "cannot stat", err);
  }
  return OpenFile{fd, static_cast<size_t>(std::max<off_t>(st.st_size, 0))};
}

}  // namespace

Result<RecordingReader> RecordingReader::open(const std::string& path) {
  IMULAB_TRY_ASSIGN(const OpenFile file, open_file(path));
  const int fd = file.fd;
  std::vector<uint8_t> bytes(file.size);
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return file_error(ErrorKind::Io, path, "read failed at " + at(done), err);
    }
    if (n == 0) break;  // shrank while reading: parse what was there
    done += static_cast<size_t>(n);
  }
  ::close(fd);
  bytes.resize(done);
  return parse(bytes, path);
}

Result<RecordingReader> RecordingReader::scan(const std::string& path, const SampleSink& on_sample) {
  IMULAB_TRY_ASSIGN(const OpenFile file, open_file(path));
  const int fd = file.fd;
  const size_t size = file.size;
  if (size == 0) {
    ::close(fd);
    return parse({}, path, &on_sample, {});
  }
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  const int map_errno = errno;
  ::close(fd);  // the mapping keeps the file
  if (map == MAP_FAILED) return file_error(ErrorKind::Io, path, "cannot map", map_errno);
  ::madvise(map, size, MADV_SEQUENTIAL);
  // Pages behind the scan are given back (a read-only private mapping
  // reloads them from the file if ever touched again), in steps of 4 MiB.
  const auto base = static_cast<uint8_t*>(map);
  const size_t page = static_cast<size_t>(::sysconf(_SC_PAGESIZE));
  size_t released = 0;
  const auto release = [&](uint64_t done) {
    const size_t upto = static_cast<size_t>(done) / page * page;
    if (upto < released + (size_t{4} << 20)) return;
    ::madvise(base + released, upto - released, MADV_DONTNEED);
    released = upto;
  };
  auto out = parse(std::span<const uint8_t>(base, size), path, &on_sample, release);
  ::munmap(map, size);
  return out;
}

Result<RecordingReader> RecordingReader::parse(std::span<const uint8_t> file, const std::string& name) {
  return parse(file, name, nullptr, {});
}

Result<RecordingReader> RecordingReader::parse(std::span<const uint8_t> file, const std::string& name,
                                               const SampleSink* on_sample,
                                               const std::function<void(uint64_t)>& release) {
  const uint64_t size = file.size();
  // --- preamble
  const size_t magic_seen = std::min<size_t>(file.size(), codec::kMagic.size());
  // size first: an empty span's data() may be null, and memcmp(nullptr, .., 0) is undefined (C17 7.24.1p2;
  // UBSan's nonnull-attribute check, found by fuzz/fuzz_recording on a one-byte input).
  if (size == 0 || std::memcmp(file.data(), codec::kMagic.data(), magic_seen) != 0)
    return file_error(ErrorKind::Parse, name,
                      "not an imulab recording: bytes 0-" + std::to_string(std::max<size_t>(magic_seen, 1) - 1) +
                          " are " + (size == 0 ? std::string("absent (empty file)") : hex_bytes(file.first(magic_seen))) +
                          ", the magic is " + hex_bytes(codec::kMagic));
  if (size < codec::kPreambleSize)
    return file_error(ErrorKind::Parse, name,
                      "cut at " + at(size) + ", inside the " + std::to_string(codec::kPreambleSize) + "-byte preamble");
  const auto preamble = file.first(codec::kPreambleSize);
  const uint32_t stored = uint32_t(preamble[12]) | uint32_t(preamble[13]) << 8 | uint32_t(preamble[14]) << 16 |
                          uint32_t(preamble[15]) << 24;
  const uint32_t computed = codec::crc32(preamble.first(12));
  if (stored != computed)
    return file_error(ErrorKind::Parse, name,
                      "preamble damaged: CRC-32 at " + at(12) + " is " + hex32(stored) + ", computed " + hex32(computed));
  RecordingReader rec;
  rec.major_ = static_cast<uint16_t>(preamble[8] | preamble[9] << 8);
  rec.minor_ = static_cast<uint16_t>(preamble[10] | preamble[11] << 8);
  if (rec.major_ != codec::kVersionMajor)
    return file_error(ErrorKind::Unsupported, name,
                      "format version " + std::to_string(rec.major_) + "." + std::to_string(rec.minor_) +
                          " (at " + at(8) + "); this reader reads version " + std::to_string(codec::kVersionMajor) +
                          ".x");

  // --- header block: without it the file does not describe itself
  const uint64_t header_at = codec::kPreambleSize;
  const BlockParse hb = codec::parse_block(file, header_at);
  if (hb.status != BlockStatus::Ok)
    return file_error(ErrorKind::Parse, name,
                      hb.status == BlockStatus::NoMarker ? "no header block marker at " + at(header_at)
                                                         : "header " + describe(hb, header_at, size));
  if (hb.block.type != static_cast<uint16_t>(codec::BlockType::Header) || hb.block.seq != 0)
    return file_error(ErrorKind::Parse, name,
                      "the block at " + at(header_at) + " is type " + std::to_string(hb.block.type) + " sequence " +
                          std::to_string(hb.block.seq) + ", not the header (type 1, sequence 0)");
  auto header = codec::decode_header(hb.block.payload);
  if (!header.ok())
    return file_error(ErrorKind::Parse, name,
                      "header block at " + at(header_at) + ": " + header.error().message);
  rec.header_ = std::move(header).value();

  // --- data blocks, resynchronising after damage
  RecoveryReport& rep = rec.report_;
  rep.file = name;
  rep.file_size = size;
  uint64_t last_seq = 0;
  std::array<uint64_t, kAllSensors.size()> next_sequence{};  // numbers each sensor's samples as read
  uint64_t samples_total = 0;
  // With a sink, one block's samples at a time; else all of them.
  std::vector<SampleRecord> block_samples;
  std::vector<SampleRecord>& decoded = on_sample ? block_samples : rec.samples_;
  uint64_t pos = header_at + hb.block.size;
  auto issue = [&](uint64_t offset, uint64_t length, std::string msg) {
    rep.issues.push_back(RecoveryIssue{offset, length, std::move(msg)});
  };
  while (pos < size) {
    const BlockParse r = codec::parse_block(file, pos);
    if (r.status != BlockStatus::Ok) {
      // Scan for the next marker that starts a block with a good checksum.
      uint64_t q = pos + 1;
      bool found = false;
      while (q + codec::kBlockOverhead <= size) {
        const auto hit = std::search(file.begin() + static_cast<std::ptrdiff_t>(q), file.end(),
                                      codec::kBlockMarker.begin(), codec::kBlockMarker.end());
        if (hit == file.end()) break;
        q = static_cast<uint64_t>(hit - file.begin());
        if (codec::parse_block(file, q).status == BlockStatus::Ok) {
          found = true;
          break;
        }
        ++q;
      }
      const uint64_t next = found ? q : size;
      std::string msg = describe(r, pos, size);
      if (found)
        msg += "; skipped " + std::to_string(next - pos) + " bytes, resynchronised at " + at(next);
      else if (next - pos > 0 && r.status != BlockStatus::Truncated && r.status != BlockStatus::ShortHeader)
        msg += "; nothing valid from there to the end of the file (" + at(size) + ")";
      issue(pos, next - pos, std::move(msg));
      pos = next;
      continue;
    }
    const codec::BlockView& b = r.block;
    const uint64_t here = pos;
    pos += b.size;
    if (release) release(here);
    if (rec.end_) {
      issue(here, size - here,
            "a block at " + at(here) + " follows the end block; " + std::to_string(size - here) + " bytes ignored");
      break;
    }
    const bool is_data = b.type == static_cast<uint16_t>(codec::BlockType::Samples);
    const bool is_end = b.type == static_cast<uint16_t>(codec::BlockType::End);
    if (!is_data && !is_end) {
      if (b.type == static_cast<uint16_t>(codec::BlockType::Header))
        issue(here, b.size, "a second header block at " + at(here) + "; ignored");
      else
        rep.notes.push_back("block type " + std::to_string(b.type) + " at " + at(here) +
                            " is unknown to this reader (a newer minor version); skipped");
      continue;
    }
    if (b.seq <= last_seq) {
      issue(here, b.size,
            "block at " + at(here) + " has sequence " + std::to_string(b.seq) + " after " + std::to_string(last_seq) +
                " (out of order); skipped");
      continue;
    }
    if (b.seq != last_seq + 1)
      issue(here, 0,
            (b.seq == last_seq + 2 ? "block " + std::to_string(last_seq + 1) + " is"
                                   : "blocks " + std::to_string(last_seq + 1) + ".." + std::to_string(b.seq - 1) + " are") +
                " missing before " + at(here));
    last_seq = b.seq;
    if (is_data) {
      if (on_sample) block_samples.clear();
      const size_t before = decoded.size();
      if (auto st = codec::decode_samples(b.payload, decoded); !st.ok()) {
        issue(here, b.size,
              "block " + std::to_string(b.seq) + " at " + at(here) + " has a valid checksum but a malformed payload: " +
                  st.error().message + "; skipped");
        continue;
      }
      for (size_t i = before; i < decoded.size(); ++i) {
        decoded[i].sequence = next_sequence[sensor_index(decoded[i].sensor)]++;
        if (on_sample) (*on_sample)(decoded[i]);
      }
      samples_total += decoded.size() - before;
      rec.blocks_.push_back(BlockInfo{b.seq, here, b.size, b.type, static_cast<uint32_t>(decoded.size() - before)});
      ++rep.data_blocks;
    } else {
      auto e = codec::decode_end(b.payload);
      if (!e.ok()) {
        issue(here, b.size, "end block at " + at(here) + ": " + e.error().message);
        continue;
      }
      rec.end_ = *e;
      rep.has_end = true;
      if (e->data_blocks != rep.data_blocks || e->samples_total != samples_total)
        issue(here, 0,
              "the end block at " + at(here) + " counts " + std::to_string(e->data_blocks) + " blocks and " +
                  std::to_string(e->samples_total) + " samples; the file holds " + std::to_string(rep.data_blocks) +
                  " and " + std::to_string(samples_total));
    }
  }
  if (!rep.has_end)
    issue(size, 0,
          "no end block: the recording was not closed (cut at " + at(size) + "); " + std::to_string(rep.data_blocks) +
              " complete sample blocks kept");
  return rec;
}

}  // namespace imulab::record
