// Every bad analysis input is a clear error (issue 9): each case below is a
// good input — a static recording of the emulated stick made by imulab
// record, or a CSV written here by hand — with one thing wrong, fed to each
// entry point that takes it (imulab allan, imulab calibrate --from; and a
// quick study's folder with one recording altered, for imulab study --from,
// whose one error line follows its progress lines). Each
// must exit 2 (bad input: apps/imulab/commands.hpp) with ONE line on stderr
// naming what was wrong and where (file, sample index or line, sensor,
// axis), and never print nan or inf. The good inputs themselves are run
// first, so that an error cannot come from a broken base.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "record/codec.hpp"
#include "record/reader.hpp"
#include "record/writer.hpp"
#include "run_command.hpp"
#include "scratch_dir.hpp"

using imulab::testing::imulab_binary;
using imulab::testing::run_command;
using imulab::testing::split_lines;
namespace record = imulab::record;

namespace {

// One directory for the whole binary (the base recording is shared by the
// tests), removed at exit.
const std::string& scratch() {
  static const imulab::testing::ScratchDir dir("imulab_bad_inputs");
  return dir.path();
}

// One static emulated recording (20 s: 2500 gyroscope samples at 125 Hz),
// made once for the whole file.
const std::string& base_recording() {
  static const std::string path = [] {
    const std::string p = scratch() + "/base.imu";
    auto r = run_command({imulab_binary(), "record", "--bus", "sim", "-o", p, "--duration", "20"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return p;
  }();
  return path;
}

// The base recording rewritten through the record writer with the gyroscope
// samples altered by `edit` (the other sensors' samples as they were).
std::string altered(const std::string& name, const std::function<void(std::vector<record::SampleRecord>&)>& edit) {
  auto reader = record::RecordingReader::open(base_recording());
  EXPECT_TRUE(reader.ok()) << reader.error().to_string();
  std::vector<record::SampleRecord> gyro, others;
  for (const auto& s : reader->samples()) (s.sensor == record::SensorId::Gyro ? gyro : others).push_back(s);
  edit(gyro);
  const std::string path = scratch() + "/" + name + ".imu";
  auto w = record::RecordingWriter::create(path, reader->header(), {.sync_each_block = false, .overwrite = true});
  EXPECT_TRUE(w.ok()) << w.error().to_string();
  for (const auto* list : {&others, &gyro})
    for (const auto& s : *list) {
      auto st = (*w)->append(s);
      EXPECT_TRUE(st.ok()) << st.error().to_string();
    }
  EXPECT_TRUE((*w)->close().ok());
  return path;
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = scratch() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// Deterministic small "noise" (no generator state: the same file every run).
double wiggle(int k, int axis) { return 0.01 * std::sin(0.7 * k + 1.3 * axis) * std::cos(0.31 * k); }

// 14 static poses (gravity along directions spread over the sphere), 250
// rows each at 100 Hz, a 0.5 s turn between them: what calibrate accel takes.
struct Row {
  double t_s;
  double x, y, z;
};
std::vector<Row> accel_rows_g() {
  std::vector<Row> rows;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  double t = 0.0;
  int k = 0;
  constexpr int kPoses = 14;
  for (int p = 0; p < kPoses; ++p) {
    const double z = 1.0 - 2.0 * (p + 0.5) / kPoses, r = std::sqrt(1.0 - z * z);
    const double x = r * std::cos(golden * p), y = r * std::sin(golden * p);
    for (int i = 0; i < 250; ++i, ++k, t += 0.01) rows.push_back({t, x + wiggle(k, 0), y + wiggle(k, 1), z + wiggle(k, 2)});
    t += 0.5;
  }
  return rows;
}

std::string csv_text(const std::vector<Row>& rows, double scale, const std::string& header) {
  std::ostringstream out;
  out.precision(9);
  out << header << "\n";
  for (const auto& r : rows) out << r.t_s << "," << r.x * scale << "," << r.y * scale << "," << r.z * scale << "\n";
  return out.str();
}

// 400 points over a sphere of 48 µT around a hard-iron offset: a mag turn.
std::vector<Row> mag_rows_uT() {
  std::vector<Row> rows;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < 400; ++k) {
    const double z = 1.0 - 2.0 * (k + 0.5) / 400.0, r = std::sqrt(1.0 - z * z);
    rows.push_back({0.01 * k, 12.0 + 48.0 * r * std::cos(golden * k) + 10 * wiggle(k, 0),
                    -7.0 + 48.0 * r * std::sin(golden * k) + 10 * wiggle(k, 1), 3.0 + 48.0 * z + 10 * wiggle(k, 2)});
  }
  return rows;
}

struct Case {
  std::string name;
  std::vector<std::string> args;       // after the binary
  std::vector<std::string> must_name;  // substrings of the one stderr line
};

bool has_nonfinite_text(const std::string& out) {
  std::string l = out;
  std::transform(l.begin(), l.end(), l.begin(), [](unsigned char c) { return std::tolower(c); });
  // As a word (printf's nan, -nan, inf; JSON's null is checked by the cases' parsers).
  static const std::regex word("(^|[^a-z])(nan|inf)([^a-z]|$)");
  return std::regex_search(l, word);
}

void expect_clear_error(const Case& c) {
  SCOPED_TRACE(c.name);
  std::vector<std::string> argv{imulab_binary()};
  argv.insert(argv.end(), c.args.begin(), c.args.end());
  const auto r = run_command(argv);
  EXPECT_EQ(r.exit_code, 2) << c.name << "\nstdout:\n" << r.out << "\nstderr:\n" << r.err;
  std::vector<std::string> lines;
  for (const auto& l : split_lines(r.err))
    if (!l.empty()) lines.push_back(l);
  ASSERT_EQ(lines.size(), 1u) << c.name << ": stderr:\n" << r.err;
  for (const auto& s : c.must_name) EXPECT_NE(lines[0].find(s), std::string::npos) << c.name << ": '" << s << "' not in: " << lines[0];
  EXPECT_FALSE(has_nonfinite_text(r.out)) << c.name << ": stdout:\n" << r.out;
}

}  // namespace

TEST(BadInputs, TheGoodInputsAreAccepted) {
  const std::string rec = base_recording();
  auto a = run_command({imulab_binary(), "allan", rec, "--json"});
  EXPECT_EQ(a.exit_code, 0) << a.err;
  EXPECT_FALSE(has_nonfinite_text(a.out));
  const std::string copy = altered("unchanged", [](auto&) {});
  auto b = run_command({imulab_binary(), "allan", copy, "--json"});
  EXPECT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(a.out.substr(a.out.find("\"samples\"")), b.out.substr(b.out.find("\"samples\"")));
  const std::string accel = write_file("accel_g.csv", csv_text(accel_rows_g(), 1.0, "t_s,a_x,a_y,a_z"));
  auto c = run_command({imulab_binary(), "calibrate", "accel", "--from", accel, "--unit", "g", "--json"});
  EXPECT_EQ(c.exit_code, 0) << c.err;
  EXPECT_FALSE(has_nonfinite_text(c.out)) << c.out;
  const std::string mag = write_file("mag_uT.csv", csv_text(mag_rows_uT(), 1.0, "t_s,m_x,m_y,m_z"));
  auto m = run_command({imulab_binary(), "calibrate", "mag", "--from", mag, "--unit", "uT", "--json"});
  EXPECT_EQ(m.exit_code, 0) << m.err;
  EXPECT_FALSE(has_nonfinite_text(m.out)) << m.out;
}

TEST(BadInputs, RecordingsForAllan) {
  using S = std::vector<record::SampleRecord>;
  const std::string out_of_order = altered("out_of_order", [](S& g) { std::swap(g[500].sample.t, g[501].sample.t); });
  const std::string duplicated = altered("duplicated", [](S& g) { g[701].sample.t = g[700].sample.t; });
  // 100 samples (0.8 s) missing after sample 899.
  const std::string gap = altered("gap", [](S& g) { g.erase(g.begin() + 900, g.begin() + 1000); });
  const std::string nan = altered("nan", [](S& g) {
    g[1200].sample.value[1] = std::nan("");
    g[1200].sample.flags |= imulab::devices::kOverflow | imulab::devices::kSaturatedY;
  });
  const std::string constant = altered("constant", [](S& g) {
    for (auto& s : g) s.sample.value[2] = 0.01, s.sample.raw[2] = 8;
  });
  const std::vector<Case> cases{
      {"out of order", {"allan", out_of_order}, {out_of_order, "gyroscope sample 501", "before"}},
      {"duplicated", {"allan", duplicated}, {duplicated, "gyroscope sample 701", "same time"}},
      {"gap", {"allan", gap}, {gap, "gyroscope sample 900", "gap"}},
      {"nan", {"allan", nan}, {nan, "gyroscope sample 1200", "axis y"}},
      {"constant", {"allan", constant}, {constant, "axis z", "constant"}},
      {"too short for --min-tau", {"allan", base_recording(), "--min-tau", "100"}, {base_recording(), "gyroscope: a fit from tau 100 s", "record longer"}},
      {"calibrate gyro: out of order", {"calibrate", "gyro", "--from", out_of_order}, {out_of_order, "gyroscope sample 501"}},
      {"calibrate gyro: duplicated", {"calibrate", "gyro", "--from", duplicated}, {duplicated, "gyroscope sample 701"}},
  };
  for (const auto& c : cases) expect_clear_error(c);
}

TEST(BadInputs, CsvForCalibrate) {
  auto accel = accel_rows_g();
  auto mag = mag_rows_uT();
  auto text_with = [](std::vector<Row> rows, const std::function<void(std::vector<Row>&)>& edit, double scale) {
    edit(rows);
    return csv_text(rows, scale, "t_s,x,y,z");
  };
  // Data rows start on line 2 (line 1 is the header): row k is line k + 2.
  const std::string out_of_order =
      write_file("a_order.csv", text_with(accel, [](auto& r) { std::swap(r[300].t_s, r[301].t_s); }, 1.0));
  const std::string duplicated =
      write_file("a_dup.csv", text_with(accel, [](auto& r) { r[401].t_s = r[400].t_s; }, 1.0));
  std::string nan_text = csv_text(accel, 1.0, "t_s,x,y,z");
  {
    // Line 52 (row 50): its y value NaN.
    std::vector<std::string> lines = split_lines(nan_text);
    std::ostringstream o;
    for (size_t i = 0; i < lines.size(); ++i) {
      if (i == 51) {
        auto p = lines[i].find(',', lines[i].find(',') + 1);
        auto q = lines[i].find(',', p + 1);
        lines[i] = lines[i].substr(0, p + 1) + "nan" + lines[i].substr(q);
      }
      o << lines[i] << "\n";
    }
    nan_text = o.str();
  }
  const std::string nan = write_file("a_nan.csv", nan_text);
  const std::string accel_in_mps2 = write_file("a_mps2.csv", text_with(accel, [](auto&) {}, 9.80665));
  const std::string mag_in_gauss = write_file("m_gauss.csv", text_with(mag, [](auto&) {}, 0.01));
  const std::string mag_in_uT = write_file("m_uT.csv", text_with(mag, [](auto&) {}, 1.0));
  const std::string mag_constant =
      write_file("m_const.csv", text_with(mag, [](auto& r) { for (auto& x : r) x.x = 20, x.y = 5, x.z = -40; }, 1.0));
  const std::string accel_constant = write_file(
      "a_const.csv", text_with(accel, [](auto& r) { for (auto& x : r) x.x = 0, x.y = 0, x.z = 1; }, 1.0));
  const std::string mag_short = write_file("m_short.csv", text_with(mag, [](auto& r) { r.resize(5); }, 1.0));
  const std::string accel_short = write_file("a_short.csv", text_with(accel, [](auto& r) { r.resize(150); }, 1.0));
  const std::vector<Case> cases{
      {"accel: out of order", {"calibrate", "accel", "--from", out_of_order, "--unit", "g"}, {out_of_order, "line 303", "before"}},
      {"accel: duplicated", {"calibrate", "accel", "--from", duplicated, "--unit", "g"}, {duplicated, "line 403", "same time"}},
      {"accel: nan", {"calibrate", "accel", "--from", nan, "--unit", "g"}, {nan, "line 52", "'nan'"}},
      {"accel: m/s² declared g", {"calibrate", "accel", "--from", accel_in_mps2, "--unit", "g"}, {accel_in_mps2, "look like m/s²"}},
      {"mag: gauss declared uT", {"calibrate", "mag", "--from", mag_in_gauss, "--unit", "uT"}, {mag_in_gauss, "look like gauss"}},
      {"mag: µT declared gauss", {"calibrate", "mag", "--from", mag_in_uT, "--unit", "gauss"}, {mag_in_uT, "look like uT"}},
      {"mag: constant", {"calibrate", "mag", "--from", mag_constant, "--unit", "uT"}, {mag_constant, "do not vary"}},
      {"accel: constant", {"calibrate", "accel", "--from", accel_constant, "--unit", "g"}, {accel_constant, "1 distinct static poses"}},
      {"mag: too short", {"calibrate", "mag", "--from", mag_short, "--unit", "uT"}, {mag_short, "5 samples"}},
      {"accel: too short", {"calibrate", "accel", "--from", accel_short, "--unit", "g"}, {accel_short, "static poses"}},
  };
  for (const auto& c : cases) expect_clear_error(c);
}

// Clipped samples are left out, counted on stderr, and the result is the one
// without them: the same as from the input with those samples deleted.
TEST(BadInputs, SaturatedSamplesAreLeftOutAndCounted) {
  using S = std::vector<record::SampleRecord>;
  constexpr double kFullScale_rad_s = 2000.0 * std::numbers::pi / 180.0;  // ITG-3200 ±2000 °/s
  const std::vector<size_t> clipped{400, 1300, 2100};
  const std::string flagged = altered("saturated", [&](S& g) {
    for (size_t i : clipped) {
      g[i].sample.value[0] = kFullScale_rad_s;
      g[i].sample.raw[0] = 32767;
      g[i].sample.flags |= imulab::devices::kSaturatedX;
    }
  });
  const std::string removed = altered("saturated_removed", [&](S& g) {
    for (auto it = clipped.rbegin(); it != clipped.rend(); ++it) g.erase(g.begin() + static_cast<std::ptrdiff_t>(*it));
  });
  auto a = run_command({imulab_binary(), "allan", flagged, "--json"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.err.find("gyroscope: 3 saturated sample(s)"), std::string::npos) << a.err;
  auto b = run_command({imulab_binary(), "allan", removed, "--json"});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(a.out.substr(a.out.find("\"samples\"")), b.out.substr(b.out.find("\"samples\"")));
  // calibrate gyro --from the same recordings: the fit is the one without them.
  auto g1 = run_command({imulab_binary(), "calibrate", "gyro", "--from", flagged, "--json"});
  ASSERT_EQ(g1.exit_code, 0) << g1.err;
  EXPECT_NE(g1.err.find("3 saturated gyroscope sample(s) left out of the fit"), std::string::npos) << g1.err;
  auto g2 = run_command({imulab_binary(), "calibrate", "gyro", "--from", removed, "--json"});
  ASSERT_EQ(g2.exit_code, 0) << g2.err;
  EXPECT_EQ(g2.err.find("saturated"), std::string::npos) << g2.err;
  EXPECT_EQ(g1.out, g2.out);
  // Five in a row: refused as a gap.
  const std::string run5 = altered("saturated_run", [&](S& g) {
    for (size_t i = 1000; i < 1005; ++i) g[i].sample.flags |= imulab::devices::kSaturatedZ;
  });
  expect_clear_error({"saturated run", {"allan", run5}, {run5, "gyroscope samples 1000 to 1004", "saturated"}});

  // A CSV in ADXL345 counts (256 LSB/g) with 30 rows of one pose clipped at +32767 on x.
  auto rows = accel_rows_g();
  std::vector<Row> kept;
  std::ostringstream clipped_csv;
  clipped_csv << "t_s,a_x,a_y,a_z\n";
  for (size_t k = 0; k < rows.size(); ++k) {
    const bool clip = k >= 320 && k < 350;
    const auto& r = rows[k];
    clipped_csv << r.t_s << "," << (clip ? 32767.0 : std::round(r.x * 256)) << "," << std::round(r.y * 256) << ","
                << std::round(r.z * 256) << "\n";
    if (!clip) kept.push_back({r.t_s, std::round(r.x * 256), std::round(r.y * 256), std::round(r.z * 256)});
  }
  const std::string with = write_file("a_clipped.csv", clipped_csv.str());
  const std::string without = write_file("a_unclipped.csv", csv_text(kept, 1.0, "t_s,a_x,a_y,a_z"));
  const std::vector<std::string> args{"--unit", "counts-per-g", "--gain", "256", "--json"};
  std::vector<std::string> c1{imulab_binary(), "calibrate", "accel", "--from", with}, c2{imulab_binary(), "calibrate", "accel", "--from", without};
  c1.insert(c1.end(), args.begin(), args.end());
  c2.insert(c2.end(), args.begin(), args.end());
  auto c = run_command(c1);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.err.find("30 saturated row(s)"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("first on line 322"), std::string::npos) << c.err;
  auto d = run_command(c2);
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(d.err.find("saturated"), std::string::npos) << d.err;
  // The fit is the file's without those rows (the source path and time of creation aside).
  auto strip = [](std::string s) {
    std::string out;
    for (const auto& l : split_lines(s))
      if (l.find("\"created\"") == std::string::npos && l.find(".csv") == std::string::npos) out += l + "\n";
    return out;
  };
  EXPECT_EQ(strip(c.out), strip(d.out));
}

// ---- imulab study --from DIR ----
// The base: a quick study (seed 4) recorded once; each case copies its
// folder and alters one experiment's recording through the record writer
// (every sample in file order, `edit` on all of them).
namespace {

const std::string& study_base() {
  static const std::string dir = [] {
    const std::string d = scratch() + "/study_base";
    auto r = run_command({imulab_binary(), "study", "--quick", "--seed", "4", "--out", d});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return d;
  }();
  return dir;
}

std::string study_copy(const std::string& name) {
  const std::string d = scratch() + "/study_" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d + "/recordings");
  for (const auto& f : std::filesystem::directory_iterator(study_base() + "/recordings"))
    if (f.is_regular_file()) std::filesystem::copy_file(f.path(), d + "/recordings/" + f.path().filename().string());
  return d;
}

std::string study_recording(const std::string& dir, const std::string& experiment) {
  return dir + "/recordings/" + experiment + ".imrec";
}

void alter_study(const std::string& dir, const std::string& experiment,
                 const std::function<void(std::vector<record::SampleRecord>&)>& edit) {
  const std::string path = study_recording(dir, experiment);
  auto reader = record::RecordingReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.error().to_string();
  std::vector<record::SampleRecord> samples = reader->samples();
  edit(samples);
  auto w = record::RecordingWriter::create(path, reader->header(), {.sync_each_block = false, .overwrite = true});
  ASSERT_TRUE(w.ok()) << w.error().to_string();
  for (const auto& s : samples) ASSERT_TRUE((*w)->append(s).ok());
  ASSERT_TRUE((*w)->close().ok());
}

// The same, written block by block with the record codec, with no check of
// the samples: for what the writer refuses to write (a NaN without the
// overflow flag), as a crafted or foreign file would hold it, checksums valid.
void craft_study(const std::string& dir, const std::string& experiment,
                 const std::function<void(std::vector<record::SampleRecord>&)>& edit) {
  namespace codec = record::codec;
  const std::string path = study_recording(dir, experiment);
  auto reader = record::RecordingReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.error().to_string();
  std::vector<record::SampleRecord> samples = reader->samples();
  edit(samples);
  const auto pre = codec::encode_preamble();
  std::vector<uint8_t> file(pre.begin(), pre.end());
  auto header = codec::encode_header(reader->header());
  ASSERT_TRUE(header.ok());
  codec::append_block(file, codec::BlockType::Header, 0, *header);
  record::EndSummary end;
  uint64_t seq = 1;
  codec::SampleBatchEncoder batch;
  for (size_t i = 0; i < samples.size(); ++i) {
    batch.add(samples[i]);
    ++end.samples_by_sensor[record::sensor_index(samples[i].sensor)];
    if (batch.count() == 4096 || i + 1 == samples.size()) {
      codec::append_block(file, codec::BlockType::Samples, seq++, batch.payload());
      batch.clear();
    }
  }
  end.data_blocks = seq - 1;
  end.samples_total = samples.size();
  end.first_t_ns = samples.front().sample.t.count();
  end.last_t_ns = samples.back().sample.t.count();
  codec::append_block(file, codec::BlockType::End, seq, codec::encode_end(end));
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(file.data()),
                                                                static_cast<std::streamsize>(file.size()));
}

// The k-th sample of `sensor` (0-based, what the messages name).
record::SampleRecord& nth(std::vector<record::SampleRecord>& v, record::SensorId sensor, size_t k) {
  for (auto& s : v)
    if (s.sensor == sensor && k-- == 0) return s;
  ADD_FAILURE() << "no such sample";
  return v.front();
}

std::vector<std::string> study_from(const std::string& dir, const std::vector<std::string>& only) {
  std::vector<std::string> argv{imulab_binary(), "study", "--from", dir, "--out", dir + "/out"};
  for (const auto& o : only) argv.insert(argv.end(), {"--only", o});
  return argv;
}

// A study's bad input: exit 2, stderr its progress lines and then ONE error
// line naming `must_name`; nothing on stdout.
void expect_study_error(const std::string& name, const std::vector<std::string>& argv,
                        const std::vector<std::string>& must_name) {
  SCOPED_TRACE(name);
  const auto r = run_command(argv);
  EXPECT_EQ(r.exit_code, 2) << name << "\nstderr:\n" << r.err;
  static const std::regex progress(R"(^imulab study: \d+/\d+ \w+: [a-z ,]+ \d+%$)");
  std::vector<std::string> other;
  for (const auto& l : split_lines(r.err))
    if (!l.empty() && !std::regex_match(l, progress)) other.push_back(l);
  ASSERT_EQ(other.size(), 1u) << name << ": stderr:\n" << r.err;
  for (const auto& s : must_name) EXPECT_NE(other[0].find(s), std::string::npos) << name << ": '" << s << "' not in: " << other[0];
  EXPECT_TRUE(r.out.empty()) << r.out;
}

// results.json of a study run that went on: no NaN in any experiment's
// results (nlohmann writes it as null; the conclusions' null is a figure of
// an experiment not run).
nlohmann::json study_results(const std::string& dir) {
  std::ifstream f(dir + "/out/results.json");
  const auto j = nlohmann::json::parse(f);
  EXPECT_EQ(j["experiments"].dump().find("null"), std::string::npos) << "a NaN in " << dir << "/out/results.json";
  return j;
}

}  // namespace

TEST(BadInputs, StudyFromTheGoodFolderIsAccepted) {
  const std::string d = study_copy("good");
  const auto r = run_command(study_from(d, {}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  const auto j = study_results(d);
  EXPECT_TRUE(j["warnings"].empty());
  for (const auto& [name, e] : j["experiments"].items()) EXPECT_TRUE(e["warnings"].empty()) << name;
}

TEST(BadInputs, StudyFromBadRecordingsIsOneLine) {
  using S = std::vector<record::SampleRecord>;
  using record::SensorId;
  const std::string order = study_copy("order");
  alter_study(order, "gyro", [](S& v) { std::swap(nth(v, SensorId::Gyro, 300).sample.t, nth(v, SensorId::Gyro, 301).sample.t); });
  const std::string dup = study_copy("dup");
  alter_study(dup, "gyro", [](S& v) { nth(v, SensorId::Gyro, 401).sample.t = nth(v, SensorId::Gyro, 400).sample.t; });
  const std::string constant = study_copy("constant");
  alter_study(constant, "gyro", [](S& v) {
    for (auto& s : v)
      if (s.sensor == SensorId::Gyro) s.sample.value[2] = 0.01;
  });
  // 2 s of gyroscope samples missing in the Allan run's still window (which starts after the 25 min warm-up).
  const std::string gap = study_copy("gap");
  alter_study(gap, "allan", [](S& v) {
    const imulab::Nanos from = v.front().sample.t + imulab::Nanos(600'000'000'000);
    std::erase_if(v, [&](const record::SampleRecord& s) {
      return s.sensor == SensorId::Gyro && s.sample.t >= from && s.sample.t < from + imulab::Nanos(2'000'000'000);
    });
  });
  // Cut short: the calibration's samples after its first minute are gone (the file closed cleanly, as a
  // recording of a shorter run would; a file cut by a crash is the same to the analysis, plus its recovery note).
  const std::string cut = study_copy("cut");
  alter_study(cut, "calibration", [](S& v) {
    const imulab::Nanos end = v.front().sample.t + imulab::Nanos(60'000'000'000);
    std::erase_if(v, [&](const record::SampleRecord& s) { return s.sample.t > end; });
  });
  const std::string nan = study_copy("nan");
  craft_study(nan, "mag", [](S& v) { nth(v, SensorId::Mag, 250).sample.value[1] = std::nan(""); });
  const std::string unchanged = study_copy("crafted_unchanged");  // the crafting itself breaks nothing
  craft_study(unchanged, "mag", [](S&) {});
  // Wrong units written: the accelerometer in g, the magnetometer in gauss.
  const std::string in_g = study_copy("in_g");
  alter_study(in_g, "accel_range", [](S& v) {
    for (auto& s : v)
      if (s.sensor == SensorId::Accel) s.sample.value /= 9.80665;
  });
  const std::string in_gauss = study_copy("in_gauss");
  alter_study(in_gauss, "mag", [](S& v) {
    for (auto& s : v)
      if (s.sensor == SensorId::Mag) s.sample.value /= 100.0;
  });
  const std::string no_mag = study_copy("no_mag");
  alter_study(no_mag, "mag", [](S& v) { std::erase_if(v, [](const record::SampleRecord& s) { return s.sensor == SensorId::Mag; }); });
  // Another study's recording (seed 5) among seed 4's.
  const std::string mixed = study_copy("mixed");
  {
    const std::string other = scratch() + "/study_seed5";
    auto r = run_command({imulab_binary(), "study", "--quick", "--seed", "5", "--only", "accel_range", "--out", other});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::filesystem::copy_file(study_recording(other, "accel_range"), study_recording(mixed, "accel_range"),
                               std::filesystem::copy_options::overwrite_existing);
  }
  const std::string missing = study_copy("missing");
  std::filesystem::remove(study_recording(missing, "mag"));

  expect_study_error("out of order", study_from(order, {"gyro"}), {study_recording(order, "gyro"), "gyroscope sample 301", "out of order"});
  expect_study_error("duplicated", study_from(dup, {"gyro"}), {study_recording(dup, "gyro"), "gyroscope sample 401", "duplicated"});
  // The reader drops the block holding it as damaged (record::validate): its window is then without samples.
  expect_study_error("nan", study_from(nan, {"mag"}), {study_recording(nan, "mag"), "window", "damaged", "malformed payload", "magnetometer value axis y is not finite"});
  {
    const auto ok = run_command(study_from(unchanged, {"mag"}));
    EXPECT_EQ(ok.exit_code, 0) << ok.err;
    EXPECT_EQ(ok.err.find("warning"), std::string::npos) << ok.err;
  }
  expect_study_error("constant", study_from(constant, {"gyro"}), {study_recording(constant, "gyro"), "gyroscope axis z is constant"});
  expect_study_error("gap", study_from(gap, {"allan"}), {study_recording(gap, "allan"), "gyroscope sample", "gap of 2", "uniform sampling"});
  expect_study_error("cut short", study_from(cut, {"calibration"}), {study_recording(cut, "calibration"), "window", "ends at t = 6", "cut short"});
  expect_study_error("accelerometer in g", study_from(in_g, {"accel_range"}), {study_recording(in_g, "accel_range"), "accelerometer's values average 1", "look like g,"});
  expect_study_error("magnetometer in gauss", study_from(in_gauss, {"mag"}), {study_recording(in_gauss, "mag"), "magnetometer's values average 0.", "look like gauss"});
  expect_study_error("no magnetometer", study_from(no_mag, {"mag"}), {study_recording(no_mag, "mag"), "no magnetometer samples", "another sensor set"});
  expect_study_error("another study", study_from(mixed, {"calibration", "accel_range"}), {study_recording(mixed, "accel_range"), "another study", "seed 5"});
  expect_study_error("missing, asked for", study_from(missing, {"mag"}), {missing, "no recording of \"mag\""});

  // A missing experiment not asked for by name: the others are analysed, and it is said.
  const auto r = run_command(study_from(missing, {}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("imulab study: warning: --from " + missing + ": no recording of \"mag\": not analysed"), std::string::npos) << r.err;
  const auto j = study_results(missing);
  EXPECT_FALSE(j["experiments"].contains("mag"));
  EXPECT_EQ(j["warnings"].size(), 1u) << j["warnings"];
}

// What can be left out is, counted; the numbers are then those without it.
TEST(BadInputs, StudyFromLeavesOutSaturatedAndOverflowedSamplesAndCountsGapsAndDamage) {
  using S = std::vector<record::SampleRecord>;
  using record::SensorId;
  // Three accelerometer readings of accel_accuracy flagged clipped, and the same recording without them.
  const std::vector<size_t> clipped{1000, 2000, 3000};
  const std::string sat = study_copy("saturated");
  alter_study(sat, "accel_accuracy", [&](S& v) {
    for (size_t k : clipped) nth(v, SensorId::Accel, k).sample.flags |= imulab::devices::kSaturatedX;
  });
  const std::string removed = study_copy("saturated_removed");
  alter_study(removed, "accel_accuracy", [&](S& v) {
    for (auto it = clipped.rbegin(); it != clipped.rend(); ++it) {
      record::SampleRecord* p = &nth(v, SensorId::Accel, *it);
      v.erase(v.begin() + (p - v.data()));
    }
  });
  // (With experiment 1, so that every figure of accel_accuracy, the calibrated ones too, is a number.)
  const auto a = run_command(study_from(sat, {"calibration", "accel_accuracy"}));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.err.find("warning: " + study_recording(sat, "accel_accuracy") + ": 3 saturated accelerometer sample(s)"), std::string::npos) << a.err;
  const auto b = run_command(study_from(removed, {"calibration", "accel_accuracy"}));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  auto ja = study_results(sat)["experiments"]["accel_accuracy"], jb = study_results(removed)["experiments"]["accel_accuracy"];
  EXPECT_EQ(ja["warnings"].size(), 1u);
  ja.erase("warnings");
  jb.erase("warnings");
  EXPECT_EQ(ja, jb);

  // An overflowed magnetometer reading (the HMC5883L's −4096: NaN, flagged) in the mag experiment: left out, counted.
  const std::string over = study_copy("overflow");
  alter_study(over, "mag", [](S& v) {
    auto& s = nth(v, SensorId::Mag, 250);
    s.sample.value[1] = std::nan("");
    s.sample.flags |= imulab::devices::kOverflow | imulab::devices::kSaturatedY;
  });
  const auto o = run_command(study_from(over, {"mag"}));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(o.err.find("1 overflowed magnetometer sample(s)"), std::string::npos) << o.err;
  study_results(over);

  // A damaged block in the middle of the gyro recording: skipped (the recovery's note), the gap it leaves counted.
  const std::string damaged = study_copy("damaged");
  {
    const std::string path = study_recording(damaged, "gyro");
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    const auto size = std::filesystem::file_size(path);
    f.seekp(static_cast<std::streamoff>(size / 2));
    const char junk[16] = {'d', 'a', 'm', 'a', 'g', 'e', 'd', '!', 'd', 'a', 'm', 'a', 'g', 'e', 'd', '!'};
    f.write(junk, sizeof junk);
  }
  const auto g = run_command(study_from(damaged, {"gyro"}));
  ASSERT_EQ(g.exit_code, 0) << g.err;
  EXPECT_NE(g.err.find("warning: " + study_recording(damaged, "gyro") + ": block at byte offset"), std::string::npos) << g.err;
  EXPECT_NE(g.err.find("gap(s) of over 1 s in the gyroscope's time stamps"), std::string::npos) << g.err;
  const auto jg = study_results(damaged)["experiments"]["gyro"];
  EXPECT_FALSE(jg["recording_complete"].get<bool>());
  EXPECT_GE(jg["warnings"].size(), 2u) << jg["warnings"];
}
