// End-to-end: imulab record --rotate-size/--rotate-interval on the emulated
// stick in virtual time. The truth is an unrotated recording of the same
// seed: the parts, read back one by one and concatenated in name order,
// must hold exactly its samples.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "record/reader.hpp"
#include "record/rotating_writer.hpp"
#include "run_command.hpp"
#include "scratch_dir.hpp"

using imulab::testing::imulab_binary;
using imulab::testing::run_command;
namespace fs = std::filesystem;
namespace record = imulab::record;

extern char** environ;

namespace {

using imulab::testing::ScratchDir;

std::vector<record::SampleRecord> samples_of(const std::string& path) {
  auto r = record::RecordingReader::open(path);
  EXPECT_TRUE(r.ok()) << path;
  if (!r.ok()) return {};
  EXPECT_TRUE(r->recovery().complete()) << r->recovery().to_string();
  return r->samples();
}

std::string extra(const record::Header& h, const std::string& key) {
  for (const auto& [k, v] : h.extra)
    if (k == key) return v;
  return "<absent>";
}

// Every part of BASE, checked complete and self-describing; their samples in name order.
std::vector<record::SampleRecord> concatenated_parts(const std::string& base, const record::Header& plain_header,
                                                     size_t* part_count) {
  auto listed = record::list_parts(base);
  EXPECT_TRUE(listed.ok());
  std::vector<std::string> names;
  for (const auto& p : *listed) names.push_back(fs::path(p.path).filename().string());
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));  // by number = the order written
  std::vector<record::SampleRecord> all;
  for (size_t i = 0; i < listed->size(); ++i) {
    const auto& p = (*listed)[i];
    auto r = record::RecordingReader::open(p.path);
    EXPECT_TRUE(r.ok()) << p.path;
    if (!r.ok()) continue;
    EXPECT_TRUE(r->recovery().complete()) << r->recovery().to_string();
    // The session's header in every part: chips, registers, seed, scenario, schedule.
    const record::Header& h = r->header();
    EXPECT_EQ(h.emulator_seed, plain_header.emulator_seed);
    EXPECT_EQ(h.scenario_toml, plain_header.scenario_toml);
    EXPECT_EQ(h.chips.size(), plain_header.chips.size());
    for (size_t c = 0; c < std::min(h.chips.size(), plain_header.chips.size()); ++c) {
      EXPECT_EQ(h.chips[c].part, plain_header.chips[c].part);
      EXPECT_EQ(h.chips[c].registers, plain_header.chips[c].registers);
      EXPECT_EQ(h.chips[c].lsb_per_unit, plain_header.chips[c].lsb_per_unit);
    }
    EXPECT_EQ(extra(h, "acquisition_schedule"), extra(plain_header, "acquisition_schedule"));
    EXPECT_EQ(extra(h, "rotation_part"), std::to_string(p.number));
    EXPECT_EQ(extra(h, "rotation_previous"), i == 0 ? "" : names[i - 1]);
    all.insert(all.end(), r->samples().begin(), r->samples().end());
  }
  *part_count = listed->size();
  return all;
}

void expect_identical(const std::vector<record::SampleRecord>& got, const std::vector<record::SampleRecord>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) ASSERT_TRUE(record::identical(got[i], want[i])) << "sample " << i;
}

}  // namespace

TEST(RecordRotation, PartsConcatenatedEqualTheUnrotatedRecordingOfTheSameSeed) {
  const ScratchDir dir("imulab_rotation");
  const std::vector<std::string> common{imulab_binary(), "record", "--bus", "sim", "--seed", "11", "--turn",
                                        "z,30,2", "--duration", "20"};
  auto plain = common;
  plain.insert(plain.end(), {"-o", dir + "/plain.imrec"});
  auto p = run_command(plain);
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const auto truth = samples_of(dir + "/plain.imrec");
  auto plain_reader = record::RecordingReader::open(dir + "/plain.imrec");
  ASSERT_TRUE(plain_reader.ok());
  // 20 s of 100 + 125 + 3 Hz.
  ASSERT_GT(truth.size(), 4500u);

  auto by_time = common;
  by_time.insert(by_time.end(), {"-o", dir + "/t/stick.imrec", "--rotate-interval", "3"});
  fs::create_directories(dir + "/t");
  auto t = run_command(by_time);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.err.find("wrote 7 part(s) of " + dir.path() + "/t/stick.imrec"), std::string::npos) << t.err;
  size_t parts = 0;
  expect_identical(concatenated_parts(dir + "/t/stick.imrec", plain_reader->header(), &parts), truth);
  EXPECT_EQ(parts, 7u);  // [0,3) .. [18,20]

  auto by_size = common;
  by_size.insert(by_size.end(), {"-o", dir + "/s/stick.imrec", "--rotate-size", "0.1"});
  fs::create_directories(dir + "/s");
  auto s = run_command(by_size);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  expect_identical(concatenated_parts(dir + "/s/stick.imrec", plain_reader->header(), &parts), truth);
  EXPECT_GE(parts, 3u);  // ~290 KB in 100 kB parts
  const auto by_size_parts = record::list_parts(dir + "/s/stick.imrec");
  ASSERT_TRUE(by_size_parts.ok());
  for (const auto& part : *by_size_parts)
    EXPECT_LE(part.bytes, 100'000u + 20'000u) << part.path;
}

TEST(RecordRotation, RetentionKeepsTheNewestPartsAcrossRuns) {
  const ScratchDir dir("imulab_rotation_keep");
  const std::vector<std::string> argv{imulab_binary(), "record",          "--bus", "sim", "--duration", "12",
                                      "-o",            dir + "/s.imrec", "--rotate-interval", "2", "--keep-files", "4"};
  auto first = run_command(argv);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  auto second = run_command(argv);  // a restart: numbered on past the first run's parts
  ASSERT_EQ(second.exit_code, 0) << second.err;
  EXPECT_NE(second.err.find("deleted "), std::string::npos) << second.err;
  auto listed = record::list_parts(dir + "/s.imrec");
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 4u);
  // Each run wrote 6 parts (12 s / 2 s): 1..6, then 7..12; the newest four remain.
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ((*listed)[i].number, 9 + i);
}

TEST(RecordRotation, CtrlCClosesTheCurrentPartCleanlyWithDurationZero) {
  const ScratchDir dir("imulab_rotation_sigint");
  auto r = run_command({imulab_binary(), "record", "--bus", "sim", "--realtime", "--duration", "0", "-o",
                        dir + "/s.imrec", "--rotate-interval", "1"},
                       {}, 2500);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto listed = record::list_parts(dir + "/s.imrec");
  ASSERT_TRUE(listed.ok());
  ASSERT_GE(listed->size(), 2u) << r.err;  // at least a second of samples before the signal
  for (const auto& p : *listed) {
    auto rd = record::RecordingReader::open(p.path);
    ASSERT_TRUE(rd.ok());
    EXPECT_TRUE(rd->recovery().complete()) << rd->recovery().to_string();  // the last one too: end block written
  }
}

// A recorder killed with SIGKILL (power cut, OOM killer) mid-part: the
// earlier parts are complete, the current one reads as cut up to its last
// synced block, and a restart numbers on after it.
TEST(RecordRotation, SigkillLeavesEarlierPartsCompleteAndTheCurrentOneRecoverable) {
  const ScratchDir dir("imulab_rotation_sigkill");
  std::vector<std::string> argv{imulab_binary(), "record", "--bus", "sim", "--realtime", "--duration", "0",
                                "-o", dir + "/s.imrec", "--rotate-interval", "1"};
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  std::this_thread::sleep_for(std::chrono::milliseconds(3200));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);

  auto listed = record::list_parts(dir + "/s.imrec");
  ASSERT_TRUE(listed.ok());
  ASSERT_GE(listed->size(), 2u);
  size_t samples = 0;
  for (size_t i = 0; i < listed->size(); ++i) {
    auto r = record::RecordingReader::open((*listed)[i].path);
    ASSERT_TRUE(r.ok()) << (*listed)[i].path;
    const bool current = i + 1 == listed->size();
    if (!current || r->recovery().has_end) {
      // (The current part has an end block only if the kill fell between
      // closing one part and starting the next: then every part is whole.)
      EXPECT_TRUE(r->recovery().complete()) << r->recovery().to_string();
    } else {
      // Cut: the missing end block is reported, and at most a block torn by the
      // kill (a write cut short between pages) before it.
      const auto& issues = r->recovery().issues;
      ASSERT_GE(issues.size(), 1u);
      ASSERT_LE(issues.size(), 2u) << r->recovery().to_string();
      EXPECT_NE(issues.back().message.find("not closed"), std::string::npos) << r->recovery().to_string();
    }
    if (!current) {
      EXPECT_GT(r->samples().size(), 100u);  // a second of 100 + 125 + 3 Hz
    }
    samples += r->samples().size();
  }
  EXPECT_GT(samples, 400u);
  // A restart after the kill: the next number, the cut part left as it is.
  const uint64_t last = listed->back().number;
  auto again = run_command({imulab_binary(), "record", "--bus", "sim", "--duration", "1", "-o", dir + "/s.imrec",
                            "--rotate-interval", "10"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  auto after = record::list_parts(dir + "/s.imrec");
  ASSERT_TRUE(after.ok());
  ASSERT_EQ(after->size(), listed->size() + 1);
  EXPECT_EQ(after->back().number, last + 1);
}

TEST(RecordRotation, BadCombinationsAreOneLineUsageErrors) {
  const ScratchDir dir("imulab_rotation_usage");
  const std::vector<std::vector<std::string>> bad = {
      {"--keep-files", "3"},
      {"--rotate-size", "1", "--overwrite"},
      {"--rotate-size", "1", "--keep-size", "1.5"},
      {"--rotate-size", "0.01"},
      {"--rotate-interval", "0.5"},
      {"--duration", "0.001"},
  };
  for (const auto& extra : bad) {
    std::vector<std::string> argv{imulab_binary(), "record", "--bus", "sim", "-o", dir + "/x.imrec"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto r = run_command(argv);
    EXPECT_EQ(r.exit_code, 2) << extra[0] << ": " << r.err;
    EXPECT_NE(r.err.find(extra[0]), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir + "/x.imrec"));
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
  auto help = run_command({imulab_binary(), "record", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  for (const char* flag : {"--rotate-size", "--rotate-interval", "--keep-files", "--keep-size", "until Ctrl-C"})
    EXPECT_NE(help.out.find(flag), std::string::npos) << flag;
}
