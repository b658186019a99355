// A file cut anywhere or damaged anywhere: the reader keeps every complete
// valid block, rejects the damaged one by its checksum, resynchronises on
// the next block and names the byte offset of each problem. The truth is
// what the writer wrote: its durable size after each flush marks every
// block boundary, and the samples appended before it are the block's.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "record/codec.hpp"
#include "record/reader.hpp"
#include "record/writer.hpp"
#include "record_test_support.hpp"

using namespace imulab;
using namespace imulab::record;
using namespace imulab::record::testing;

namespace {

struct Written {
  std::vector<uint8_t> bytes;
  uint64_t header_end = 0;                     // first byte after the header block
  std::vector<uint64_t> block_end;             // end of data block i (from the writer)
  std::vector<std::vector<SampleRecord>> block_samples;
  uint64_t end_block_at = 0;                   // where the end block starts
};

// A small recording: `blocks` data blocks of 1..4 samples, then the end block.
Written small_recording(const TempDir& dir, size_t blocks = 6) {
  Written w;
  Header h = full_header();
  h.chips.resize(1);
  h.calibration_toml = "x = 1\n";
  h.extra.clear();
  const auto samples = synthetic_samples(40, 9);
  const std::string path = dir.file("small.imrec");
  auto wr = RecordingWriter::create(path, h);
  if (!wr.ok()) throw std::runtime_error(wr.error().to_string());
  w.header_end = (*wr)->durable_bytes();
  size_t next = 0;
  for (size_t b = 0; b < blocks; ++b) {
    std::vector<SampleRecord> in_block;
    for (size_t k = 0; k < 1 + b % 4; ++k) {
      if (!(*wr)->append(samples[next]).ok()) throw std::runtime_error("append");
      in_block.push_back(samples[next++]);
    }
    if (!(*wr)->flush().ok()) throw std::runtime_error("flush");
    w.block_end.push_back((*wr)->durable_bytes());
    w.block_samples.push_back(in_block);
  }
  w.end_block_at = (*wr)->durable_bytes();
  if (!(*wr)->close().ok()) throw std::runtime_error("close");
  w.bytes = read_bytes(path);
  return w;
}

uint64_t block_start(const Written& w, size_t i) { return i == 0 ? w.header_end : w.block_end[i - 1]; }

std::vector<SampleRecord> samples_of_blocks(const Written& w, const std::vector<size_t>& blocks) {
  std::vector<SampleRecord> out;
  for (size_t b : blocks) out.insert(out.end(), w.block_samples[b].begin(), w.block_samples[b].end());
  return out;
}

bool has_issue_at(const RecoveryReport& r, uint64_t offset) {
  const std::string text = "byte offset " + std::to_string(offset);
  for (const auto& i : r.issues)
    if (i.offset == offset && i.message.find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(Recovery, ACutAtEveryByteKeepsExactlyTheBlocksCompleteBeforeIt) {
  TempDir dir;
  const Written w = small_recording(dir);
  ASSERT_EQ(w.bytes.size(), w.end_block_at + codec::kBlockOverhead + codec::kEndPayloadSize);
  for (uint64_t cut = 0; cut <= w.bytes.size(); ++cut) {
    const std::span<const uint8_t> part(w.bytes.data(), cut);
    auto rec = RecordingReader::parse(part, "cut.imrec");
    const std::string ctx = "cut at " + std::to_string(cut);
    if (cut < w.header_end) {
      // No header, no recording: an error naming where the file ends or the header block.
      ASSERT_FALSE(rec.ok()) << ctx;
      const std::string msg = rec.error().to_string();
      EXPECT_NE(msg.find("cut.imrec"), std::string::npos) << msg;
      if (cut == 0)
        EXPECT_NE(msg.find("empty file"), std::string::npos) << msg;
      else if (cut < 16)
        EXPECT_NE(msg.find("byte offset " + std::to_string(cut) + ", inside the 16-byte preamble"), std::string::npos)
            << msg;
      else
        EXPECT_NE(msg.find("header block at byte offset 16 is cut"), std::string::npos) << msg;
      continue;
    }
    ASSERT_TRUE(rec.ok()) << ctx << ": " << rec.error().to_string();
    const RecoveryReport& rep = rec->recovery();
    std::vector<size_t> complete;
    size_t cut_block = w.block_end.size();  // index of the block the cut falls in (size(): the end block)
    bool on_boundary = cut == w.header_end;
    for (size_t i = 0; i < w.block_end.size(); ++i) {
      if (w.block_end[i] <= cut) complete.push_back(i);
      if (w.block_end[i] == cut) on_boundary = true;
      if (block_start(w, i) < cut && cut < w.block_end[i]) cut_block = i;
    }
    expect_same_samples(rec->samples(), samples_of_blocks(w, complete), ctx);
    ASSERT_EQ(rec->blocks().size(), complete.size()) << ctx;
    for (size_t i = 0; i < complete.size(); ++i) EXPECT_EQ(rec->blocks()[i].offset, block_start(w, i)) << ctx;
    if (cut == w.bytes.size()) {
      EXPECT_TRUE(rep.complete()) << rep.to_string();
      continue;
    }
    EXPECT_FALSE(rep.complete()) << ctx;
    EXPECT_FALSE(rep.has_end) << ctx;
    // The missing end block is reported at the cut.
    EXPECT_TRUE(has_issue_at(rep, cut)) << ctx << "\n" << rep.to_string();
    if (on_boundary) {
      EXPECT_EQ(rep.issues.size(), 1u) << ctx << "\n" << rep.to_string();
    } else {
      const uint64_t start = cut_block < w.block_end.size() ? block_start(w, cut_block) : w.end_block_at;
      EXPECT_TRUE(has_issue_at(rep, start)) << ctx << "\n" << rep.to_string();
      EXPECT_EQ(rep.issues.size(), 2u) << ctx << "\n" << rep.to_string();
    }
  }
}

TEST(Recovery, AFlippedByteAnywhereLosesOnlyItsBlock) {
  TempDir dir;
  const Written w = small_recording(dir);
  for (uint64_t at = w.header_end; at < w.bytes.size(); ++at) {
    for (uint8_t mask : {uint8_t(0x01), uint8_t(0x80), uint8_t(0xFF)}) {
      auto bytes = w.bytes;
      bytes[at] ^= mask;
      auto rec = RecordingReader::parse(bytes, "flip.imrec");
      const std::string ctx = "byte " + std::to_string(at) + " ^ " + std::to_string(mask);
      ASSERT_TRUE(rec.ok()) << ctx << ": " << rec.error().to_string();
      const RecoveryReport& rep = rec->recovery();
      EXPECT_FALSE(rep.complete()) << ctx;
      std::vector<size_t> kept;
      size_t hit = w.block_end.size();
      for (size_t i = 0; i < w.block_end.size(); ++i) {
        if (block_start(w, i) <= at && at < w.block_end[i])
          hit = i;
        else
          kept.push_back(i);
      }
      expect_same_samples(rec->samples(), samples_of_blocks(w, kept), ctx);
      const uint64_t start = hit < w.block_end.size() ? block_start(w, hit) : w.end_block_at;
      EXPECT_TRUE(has_issue_at(rep, start)) << ctx << "\n" << rep.to_string();
      EXPECT_EQ(rep.has_end, hit != w.block_end.size()) << ctx;
      if (hit < w.block_end.size() && hit + 1 < w.block_end.size()) {
        // ... and the reader says how far it skipped.
        const auto& first = rep.issues.front();
        EXPECT_EQ(first.length, w.block_end[hit] - start) << ctx;
        EXPECT_NE(first.message.find("resynchronised at byte offset " + std::to_string(w.block_end[hit])),
                  std::string::npos)
            << first.message;
      }
    }
  }
}

TEST(Recovery, ACorruptedPayloadIsNamedAsAChecksumFailure) {
  TempDir dir;
  const Written w = small_recording(dir);
  auto bytes = w.bytes;
  const uint64_t start = block_start(w, 2);
  bytes[start + codec::kBlockHeaderSize + 10] ^= 0x10;
  auto rec = RecordingReader::parse(bytes, "crc.imrec");
  ASSERT_TRUE(rec.ok());
  const auto& first = rec->recovery().issues.front();
  EXPECT_EQ(first.offset, start);
  EXPECT_NE(first.message.find("block at byte offset " + std::to_string(start) + " fails its CRC-32"), std::string::npos)
      << first.message;
  EXPECT_TRUE(rec->recovery().has_end);
}

TEST(Recovery, GarbageBetweenBlocksIsSkippedAndEveryBlockKept) {
  TempDir dir;
  const Written w = small_recording(dir);
  auto bytes = w.bytes;
  const uint64_t at = w.block_end[2];
  // A torn write's leftovers: a block marker, then noise.
  std::vector<uint8_t> junk = {'I', 'M', 'B', 'K', 9, 0, 0, 0};
  for (int i = 0; i < 29; ++i) junk.push_back(static_cast<uint8_t>(i * 37 + 11));
  bytes.insert(bytes.begin() + static_cast<std::ptrdiff_t>(at), junk.begin(), junk.end());
  auto rec = RecordingReader::parse(bytes, "junk.imrec");
  ASSERT_TRUE(rec.ok());
  std::vector<size_t> all(w.block_end.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  expect_same_samples(rec->samples(), samples_of_blocks(w, all), "junk");
  const auto& rep = rec->recovery();
  ASSERT_EQ(rep.issues.size(), 1u) << rep.to_string();
  EXPECT_EQ(rep.issues[0].offset, at);
  EXPECT_EQ(rep.issues[0].length, junk.size());
  EXPECT_TRUE(rep.has_end);
}

TEST(Recovery, AMissingBlockIsReportedAsAGapInTheSequence) {
  TempDir dir;
  const Written w = small_recording(dir);
  auto bytes = w.bytes;
  bytes.erase(bytes.begin() + static_cast<std::ptrdiff_t>(block_start(w, 3)),
              bytes.begin() + static_cast<std::ptrdiff_t>(w.block_end[3]));
  auto rec = RecordingReader::parse(bytes, "gap.imrec");
  ASSERT_TRUE(rec.ok());
  expect_same_samples(rec->samples(), samples_of_blocks(w, {0, 1, 2, 4, 5}), "gap");
  const auto& rep = rec->recovery();
  bool gap = false, end_mismatch = false;
  for (const auto& i : rep.issues) {
    gap |= i.message.find("block 4 is missing before byte offset " + std::to_string(block_start(w, 3))) !=
           std::string::npos;
    end_mismatch |= i.message.find("counts 6 blocks") != std::string::npos;
  }
  EXPECT_TRUE(gap) << rep.to_string();
  EXPECT_TRUE(end_mismatch) << rep.to_string();
}

TEST(Recovery, WrongMagicIsNotARecording) {
  TempDir dir;
  const Written w = small_recording(dir);
  auto bytes = w.bytes;
  bytes[3] = 'X';
  auto rec = RecordingReader::parse(bytes, "magic.imrec");
  ASSERT_FALSE(rec.ok());
  EXPECT_EQ(rec.error().kind, ErrorKind::Parse);
  EXPECT_NE(rec.error().to_string().find("magic.imrec: parse error: not an imulab recording: bytes 0-7 are 89 49 4D 58"),
            std::string::npos)
      << rec.error().to_string();
  const std::string text = "t_s,raw_x\r\n1,2\r\n";
  auto csv = RecordingReader::parse(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()),
                                    "a.csv");
  ASSERT_FALSE(csv.ok());
  EXPECT_NE(csv.error().message.find("not an imulab recording"), std::string::npos);
}

TEST(Recovery, AnotherMajorVersionIsRefusedAndANewerMinorIsRead) {
  TempDir dir;
  const Written w = small_recording(dir);
  auto bytes = w.bytes;
  const auto v2 = codec::encode_preamble(2, 0);
  std::copy(v2.begin(), v2.end(), bytes.begin());
  auto rec = RecordingReader::parse(bytes, "v2.imrec");
  ASSERT_FALSE(rec.ok());
  EXPECT_EQ(rec.error().kind, ErrorKind::Unsupported);
  EXPECT_NE(rec.error().message.find("format version 2.0 (at byte offset 8); this reader reads version 1.x"),
            std::string::npos)
      << rec.error().message;

  // A damaged version field is caught by the preamble's CRC, not misread.
  bytes = w.bytes;
  bytes[8] = 7;
  rec = RecordingReader::parse(bytes, "v7.imrec");
  ASSERT_FALSE(rec.ok());
  EXPECT_NE(rec.error().message.find("preamble damaged: CRC-32 at byte offset 12"), std::string::npos);

  // Version 1.3 with a block type this reader does not know: skipped with a note.
  bytes = w.bytes;
  const auto v13 = codec::encode_preamble(1, 3);
  std::copy(v13.begin(), v13.end(), bytes.begin());
  std::vector<uint8_t> unknown;
  const uint8_t payload[3] = {1, 2, 3};
  codec::append_block(unknown, static_cast<codec::BlockType>(40), 99, payload);
  bytes.insert(bytes.begin() + static_cast<std::ptrdiff_t>(w.block_end[1]), unknown.begin(), unknown.end());
  rec = RecordingReader::parse(bytes, "v13.imrec");
  ASSERT_TRUE(rec.ok()) << rec.error().to_string();
  EXPECT_EQ(rec->version_minor(), 3);
  EXPECT_TRUE(rec->recovery().complete()) << rec->recovery().to_string();
  ASSERT_EQ(rec->recovery().notes.size(), 1u);
  EXPECT_NE(rec->recovery().notes[0].find("block type 40"), std::string::npos);
  EXPECT_EQ(rec->samples().size(), 1u + 2 + 3 + 4 + 1 + 2);
}

TEST(Recovery, ADamagedHeaderIsAnErrorNamingItsOffset) {
  TempDir dir;
  const Written w = small_recording(dir);
  auto bytes = w.bytes;
  bytes[40] ^= 0x20;
  auto rec = RecordingReader::parse(bytes, "hdr.imrec");
  ASSERT_FALSE(rec.ok());
  EXPECT_NE(rec.error().message.find("header block at byte offset 16 fails its CRC-32"), std::string::npos)
      << rec.error().message;
}

TEST(Recovery, OpenNamesAMissingFileAndItsErrno) {
  auto rec = RecordingReader::open("/nonexistent/dir/x.imrec");
  ASSERT_FALSE(rec.ok());
  EXPECT_EQ(rec.error().errno_value, ENOENT);
  EXPECT_NE(rec.error().to_string().find("/nonexistent/dir/x.imrec"), std::string::npos);
}

TEST(Recovery, TruncatedFileOnDiskReadsAsCut) {
  TempDir dir;
  const Written w = small_recording(dir);
  const std::string path = dir.file("small.imrec");
  const uint64_t cut = block_start(w, 4) + 7;
  ASSERT_EQ(::truncate(path.c_str(), static_cast<off_t>(cut)), 0);
  auto rec = RecordingReader::open(path);
  ASSERT_TRUE(rec.ok());
  expect_same_samples(rec->samples(), samples_of_blocks(w, {0, 1, 2, 3}), "truncated");
  const std::string text = rec->recovery().to_string();
  EXPECT_NE(text.find(path + ": block at byte offset " + std::to_string(block_start(w, 4)) + " is cut in its 20-byte"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("no end block"), std::string::npos) << text;
}

// RecordingReader::scan streams what open() keeps: the same samples in the
// same order (sequence numbers included), the same blocks and the same
// recovery report, intact, cut or damaged; and over a file of more than the
// 4 MiB it releases at a time.
TEST(Recovery, ScanHandsOverExactlyWhatOpenKeeps) {
  TempDir dir;
  const Written w = small_recording(dir);
  auto cut = w.bytes;
  cut.resize(block_start(w, 4) + 7);
  auto flipped = w.bytes;
  flipped[block_start(w, 2) + codec::kBlockHeaderSize + 3] ^= 0x40;
  // Big: ~9 MB of synthetic samples in blocks of 500.
  const std::string big = dir.file("big.imrec");
  {
    auto wr = RecordingWriter::create(big, full_header());
    ASSERT_TRUE(wr.ok()) << wr.error().to_string();
    const auto samples = synthetic_samples(150'000, 3);
    for (size_t i = 0; i < samples.size(); ++i) {
      ASSERT_TRUE((*wr)->append(samples[i]).ok());
      if (i % 500 == 499) ASSERT_TRUE((*wr)->flush().ok());
    }
    ASSERT_TRUE((*wr)->close().ok());
  }
  ASSERT_GT(std::filesystem::file_size(big), 8u << 20);
  const std::vector<std::pair<std::string, std::vector<uint8_t>>> variants = {
      {"intact", w.bytes}, {"cut", cut}, {"flipped", flipped}, {"empty", {}}};
  std::vector<std::string> paths;
  for (const auto& [name, bytes] : variants) {
    paths.push_back(dir.file(name + ".imrec"));
    std::ofstream(paths.back(), std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                         static_cast<std::streamsize>(bytes.size()));
  }
  paths.push_back(big);
  for (const auto& path : paths) {
    auto whole = RecordingReader::open(path);
    std::vector<SampleRecord> streamed;
    auto scanned = RecordingReader::scan(path, [&](const SampleRecord& s) { streamed.push_back(s); });
    ASSERT_EQ(whole.ok(), scanned.ok()) << path;
    if (!whole.ok()) {
      EXPECT_EQ(whole.error().to_string(), scanned.error().to_string());
      continue;
    }
    expect_same_samples(streamed, whole->samples(), path);
    for (size_t i = 0; i < streamed.size(); ++i) ASSERT_EQ(streamed[i].sequence, whole->samples()[i].sequence) << i;
    EXPECT_TRUE(scanned->samples().empty());
    EXPECT_EQ(scanned->blocks().size(), whole->blocks().size()) << path;
    EXPECT_EQ(scanned->recovery().to_string(), whole->recovery().to_string()) << path;
    EXPECT_EQ(scanned->end().has_value(), whole->end().has_value()) << path;
  }
  EXPECT_FALSE(RecordingReader::scan(dir.file("absent.imrec"), [](const SampleRecord&) {}).ok());
}
