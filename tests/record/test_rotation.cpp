// Rotating recordings (FORMAT.md §10): every part is a complete recording
// with the session's header; the parts' samples, concatenated in name
// order, are exactly the samples appended (none lost, none repeated);
// retention deletes the oldest parts only; a SIGKILLed writer leaves its
// current part readable up to its last flush.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "record/reader.hpp"
#include "record/rotating_writer.hpp"
#include "record_test_support.hpp"

using namespace imulab;
using namespace imulab::record;
using namespace imulab::record::testing;
namespace fs = std::filesystem;

namespace {

// Wall time for the names: 2026-03-01T12:00:00Z, then a second a part.
struct FakeUtc {
  int64_t next_ns = 1'772'366'400'000'000'000;
  int64_t step_ns = 1'000'000'000;
  int64_t operator()() {
    const int64_t t = next_ns;
    next_ns += step_ns;
    return t;
  }
};

std::string value_of(const Header& h, const std::string& key) {
  for (const auto& [k, v] : h.extra)
    if (k == key) return v;
  return "<absent>";
}

// Reads every part; each must be complete and carry the session's header.
std::vector<SampleRecord> read_parts(const std::vector<std::string>& paths, const Header& session) {
  std::vector<SampleRecord> all;
  for (size_t i = 0; i < paths.size(); ++i) {
    auto r = RecordingReader::open(paths[i]);
    EXPECT_TRUE(r.ok()) << paths[i];
    if (!r.ok()) return all;
    EXPECT_TRUE(r->recovery().complete()) << r->recovery().to_string();
    const Header& h = r->header();
    EXPECT_EQ(h.start_time_utc, session.start_time_utc);
    EXPECT_EQ(h.chips.size(), session.chips.size());
    EXPECT_EQ(h.calibration_toml, session.calibration_toml);
    EXPECT_EQ(h.emulator_seed, session.emulator_seed);
    // The session's extra pairs first, then the part's own.
    EXPECT_EQ(h.extra.size(), session.extra.size() + 2);
    for (size_t k = 0; k < session.extra.size(); ++k) EXPECT_EQ(h.extra[k], session.extra[k]);
    EXPECT_EQ(value_of(h, "rotation_previous"), i == 0 ? "" : fs::path(paths[i - 1]).filename().string());
    all.insert(all.end(), r->samples().begin(), r->samples().end());
  }
  return all;
}

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

WriterOptions small_blocks() {
  WriterOptions w;
  w.max_samples_per_block = 32;
  w.sync_each_block = false;  // speed; durability is test_durability's
  return w;
}

}  // namespace

TEST(RotationNames, NumberFirstThenUtcStampThenTheExtension) {
  EXPECT_EQ(part_path("/var/lib/imulab/stick.imrec", 7, 1'772'366'400'000'000'000),
            "/var/lib/imulab/stick.000007.20260301T120000Z.imrec");
  EXPECT_EQ(part_path("stick", 12, 0), "stick.000012.19700101T000000Z");
}

TEST(Rotation, BySizeEveryPartCompleteAndTheConcatenationIsTheStream) {
  TempDir dir;
  const Header h = full_header();
  const auto samples = synthetic_samples(3000);
  RotationOptions rot;
  rot.max_part_bytes = 20'000;
  std::vector<RotatingWriter::Event> events;
  auto w = RotatingWriter::create(dir.file("run.imrec"), h, rot, small_blocks(),
                                  [&](const RotatingWriter::Event& e) { events.push_back(e); }, FakeUtc{});
  ASSERT_TRUE(w.ok()) << w.error().to_string();
  for (const auto& s : samples) ASSERT_TRUE((*w)->append(s).ok());
  ASSERT_TRUE((*w)->close().ok());
  const auto parts = (*w)->parts();
  // ~165 KB of samples in 20 KB parts.
  ASSERT_GE(parts.size(), 7u);
  ASSERT_EQ(events.size(), parts.size());
  for (size_t i = 0; i < parts.size(); ++i) {
    EXPECT_EQ(events[i].kind, RotatingWriter::Event::Kind::Started);
    EXPECT_EQ(events[i].path, parts[i]);
    const uint64_t size = fs::file_size(parts[i]);
    // At most one block (32 samples of at most 126 bytes, framed) and the end block past the limit.
    EXPECT_LE(size, rot.max_part_bytes + 24 + 4 + 32 * 126 + 80) << parts[i];
    if (i + 1 < parts.size()) {
      EXPECT_GE(size, rot.max_part_bytes) << parts[i];
    }
  }
  expect_same_samples(read_parts(parts, h), samples, "concatenated parts");
  // The names sort in the order written, numbered from 1.
  std::vector<std::string> expected;
  for (const auto& p : parts) expected.push_back(fs::path(p).filename().string());
  EXPECT_EQ(names_in(dir.path()), expected);
  EXPECT_EQ(expected.front(), "run.000001.20260301T120000Z.imrec");
  auto second = RecordingReader::open(parts[1]);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(value_of(second->header(), "rotation_part"), "2");
}

TEST(Rotation, ByIntervalEachPartHoldsOneIntervalOfSampleTime) {
  TempDir dir;
  const Header h = full_header();
  auto samples = synthetic_samples(2000);
  const Nanos t0(5'000'000'000);
  for (size_t i = 0; i < samples.size(); ++i) samples[i].sample.t = t0 + Nanos(int64_t(i) * 3'000'000);  // 6 s
  // A gap of 4.1 s (a stalled bus): no empty part for the missing interval.
  for (size_t i = 1500; i < samples.size(); ++i) samples[i].sample.t += Nanos(4'100'000'000);
  RotationOptions rot;
  rot.max_part_span = Nanos(1'000'000'000);
  auto w = RotatingWriter::create(dir.file("run.imrec"), h, rot, small_blocks(), {}, FakeUtc{});
  ASSERT_TRUE(w.ok()) << w.error().to_string();
  for (const auto& s : samples) ASSERT_TRUE((*w)->append(s).ok());
  ASSERT_TRUE((*w)->close().ok());
  const auto parts = (*w)->parts();
  // [5,6) [6,7) [7,8) [8,9) [9,9.5), then after the gap [13.6,14) [14,15) [15,15.1)
  ASSERT_EQ(parts.size(), 8u);
  size_t n = 0;
  for (const auto& p : parts) {
    auto r = RecordingReader::open(p);
    ASSERT_TRUE(r.ok());
    ASSERT_FALSE(r->samples().empty()) << p;
    const int64_t first = r->samples().front().sample.t.count();
    const int64_t interval = (first - t0.count()) / 1'000'000'000;
    for (const auto& s : r->samples()) {
      EXPECT_GE(s.sample.t.count(), t0.count() + interval * 1'000'000'000) << p;
      EXPECT_LT(s.sample.t.count(), t0.count() + (interval + 1) * 1'000'000'000) << p;
    }
    n += r->samples().size();
  }
  EXPECT_EQ(n, samples.size());
  expect_same_samples(read_parts(parts, h), samples, "concatenated parts");
}

TEST(Rotation, ARestartNumbersPastTheExistingPartsAndRetentionDeletesTheOldestOnly) {
  TempDir dir;
  const Header h = full_header();
  const auto samples = synthetic_samples(1200);
  RotationOptions rot;
  rot.max_part_bytes = 20'000;
  // A first run: parts 1..4. Other files in the folder must survive.
  std::ofstream(dir.file("run.imrec")) << "not a part";
  std::ofstream(dir.file("run.notes.txt")) << "x";
  std::ofstream(dir.file("other.000001.20260301T120000Z.imrec")) << "another base";
  std::ofstream(dir.file("run.000002.2026030XT120000Z.imrec")) << "not a stamp";
  {
    auto w = RotatingWriter::create(dir.file("run.imrec"), h, rot, small_blocks(), {}, FakeUtc{});
    ASSERT_TRUE(w.ok()) << w.error().to_string();
    for (size_t i = 0; i < 1200; ++i) ASSERT_TRUE((*w)->append(samples[i]).ok());
    ASSERT_TRUE((*w)->close().ok());
    ASSERT_EQ((*w)->parts().size(), 4u);
  }
  // The second run's wall clock is a year behind (no RTC, before NTP): its
  // numbers still sort after the first run's.
  rot.keep_parts = 3;
  FakeUtc behind;
  behind.next_ns -= 365LL * 86400 * 1'000'000'000;
  std::vector<std::string> deleted;
  auto w = RotatingWriter::create(
      dir.file("run.imrec"), h, rot, small_blocks(),
      [&](const RotatingWriter::Event& e) {
        if (e.kind == RotatingWriter::Event::Kind::Deleted) deleted.push_back(fs::path(e.path).filename().string());
        EXPECT_NE(e.kind, RotatingWriter::Event::Kind::DeleteFailed) << e.detail;
      },
      behind);
  ASSERT_TRUE(w.ok()) << w.error().to_string();
  EXPECT_EQ(fs::path((*w)->current_path()).filename().string(), "run.000005.20250301T120000Z.imrec");
  // Five parts on disk, three kept: 1 and 2 go at once.
  ASSERT_EQ(deleted.size(), 2u);
  EXPECT_EQ(deleted[0].substr(0, 10), "run.000001");
  EXPECT_EQ(deleted[1].substr(0, 10), "run.000002");
  for (size_t i = 0; i < 500; ++i) ASSERT_TRUE((*w)->append(samples[i]).ok());
  ASSERT_TRUE((*w)->close().ok());
  ASSERT_EQ((*w)->parts().size(), 2u);  // 5 and 6; starting 6 deleted 3
  ASSERT_EQ(deleted.size(), 3u);
  EXPECT_EQ(deleted[2].substr(0, 10), "run.000003");
  auto listed = list_parts(dir.file("run.imrec"));
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 3u);
  EXPECT_EQ((*listed)[0].number, 4u);
  EXPECT_EQ((*listed)[1].number, 5u);
  EXPECT_EQ((*listed)[2].number, 6u);
  for (const char* other : {"run.imrec", "run.notes.txt", "other.000001.20260301T120000Z.imrec",
                            "run.000002.2026030XT120000Z.imrec"})
    EXPECT_TRUE(fs::exists(dir.file(other))) << other;
  // Names sort in number order although the stamps went back a year.
  std::vector<std::string> names;
  for (const auto& p : *listed) names.push_back(fs::path(p.path).filename().string());
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
}

TEST(Rotation, ATotalSizeLimitKeepsTheNewestPartsWithinIt) {
  TempDir dir;
  const Header h = full_header();
  const auto samples = synthetic_samples(4000);
  RotationOptions rot;
  rot.max_part_bytes = 20'000;
  rot.keep_bytes = 70'000;  // the current part's 20 000 reserved: at most 50 000 of older parts
  std::vector<uint64_t> deleted_numbers;
  auto w = RotatingWriter::create(dir.file("run.imrec"), h, rot, small_blocks(),
                                  [&](const RotatingWriter::Event& e) {
                                    if (e.kind == RotatingWriter::Event::Kind::Deleted)
                                      deleted_numbers.push_back(std::stoull(fs::path(e.path).filename().string().substr(4, 6)));
                                  },
                                  FakeUtc{});
  ASSERT_TRUE(w.ok());
  for (const auto& s : samples) {
    ASSERT_TRUE((*w)->append(s).ok());
    uint64_t total = 0;
    const auto on_disk = list_parts(dir.file("run.imrec"));
    ASSERT_TRUE(on_disk.ok());
    for (const auto& p : *on_disk) total += p.bytes;
    // The budget, plus the current part's overshoot of one block.
    ASSERT_LE(total, rot.keep_bytes + 32 * 126 + 24);
  }
  ASSERT_TRUE((*w)->close().ok());
  const auto parts = (*w)->parts();
  ASSERT_GE(parts.size(), 9u);
  // Deleted: exactly the oldest, in order; kept: the newest.
  const auto listed = list_parts(dir.file("run.imrec")).value();
  ASSERT_EQ(deleted_numbers.size() + listed.size(), parts.size());
  for (size_t i = 0; i < deleted_numbers.size(); ++i) EXPECT_EQ(deleted_numbers[i], i + 1);
  for (size_t i = 0; i < listed.size(); ++i) EXPECT_EQ(listed[i].number, deleted_numbers.size() + 1 + i);
  EXPECT_GE(listed.size(), 3u);  // 2 older of ~20 KB and the current one
}

TEST(Rotation, ASigkilledWriterLeavesEarlierPartsCompleteAndTheCurrentOneRecoverable) {
  TempDir dir;
  const auto samples = synthetic_samples(2500);
  const size_t flushed = 2100;
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipefd[0]);
    RotationOptions rot;
    rot.max_part_bytes = 30'000;
    auto w = RotatingWriter::create(dir.file("run.imrec"), full_header(), rot, small_blocks(), {}, FakeUtc{});
    if (!w.ok()) ::_exit(2);
    for (size_t i = 0; i < flushed; ++i)
      if (!(*w)->append(samples[i]).ok()) ::_exit(3);
    if (!(*w)->flush().ok()) ::_exit(4);
    // Appended, not flushed: lost with the process (at most a block).
    for (size_t i = flushed; i < flushed + 10; ++i) (void)(*w)->append(samples[i]);
    const char ready = 'k';
    (void)::write(pipefd[1], &ready, 1);
    for (;;) ::pause();
  }
  ::close(pipefd[1]);
  char c = 0;
  ASSERT_EQ(::read(pipefd[0], &c, 1), 1);
  ::close(pipefd[0]);
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  auto listed = list_parts(dir.file("run.imrec"));
  ASSERT_TRUE(listed.ok());
  ASSERT_GE(listed->size(), 3u);
  std::vector<SampleRecord> all;
  for (size_t i = 0; i < listed->size(); ++i) {
    auto r = RecordingReader::open((*listed)[i].path);
    ASSERT_TRUE(r.ok());
    const bool last = i + 1 == listed->size();
    EXPECT_EQ(r->recovery().complete(), !last) << r->recovery().to_string();
    if (last) {
      EXPECT_FALSE(r->recovery().has_end);
    }
    all.insert(all.end(), r->samples().begin(), r->samples().end());
  }
  // Everything flushed is there, in order; what was not is a whole number of missing samples at the end.
  ASSERT_GE(all.size(), flushed);
  ASSERT_LE(all.size(), flushed + 10);
  expect_same_samples(all, std::vector<SampleRecord>(samples.begin(), samples.begin() + all.size()), "after SIGKILL");
}
