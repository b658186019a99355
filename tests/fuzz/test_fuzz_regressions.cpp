// Inputs the libFuzzer harnesses of fuzz/ found (fuzz/README.md), each one
// as the harness fed it. Issue 9: every bad input a clear error, on one line.
#include <gtest/gtest.h>

#include <string>

#include "calib/calibration_file.hpp"
#include "calib/csv_import.hpp"
#include "eval/evaluate.hpp"
#include "fusion/registry.hpp"
#include "record/codec.hpp"
#include "record/reader.hpp"
#include "sim/stick.hpp"

namespace imulab {
namespace {

void expect_one_line(const Error& e) {
  const std::string s = e.to_string();
  EXPECT_FALSE(e.message.empty());
  EXPECT_EQ(s.find('\n'), std::string::npos) << s;
  EXPECT_EQ(s.find('\r'), std::string::npos) << s;
}

TEST(ErrorText, ControlCharactersInAMessageAreEscaped) {
  Error e = make_error(ErrorKind::Parse, std::string("saw 'n\nx\ry\tz\x01\x7f'"));
  e.device = "a\nfile";
  EXPECT_EQ(e.to_string(), "a\\nfile: parse error: saw 'n\\nx\\ry\\tz\\x01\\x7F'");
}

// fuzz.calibration, crash-5e29fa77: `version = n` then a line break; toml++'s
// description quotes what it saw, the line break included.
TEST(FuzzRegression, CalibrationTomlErrorQuotingALineBreak) {
  const std::string text =
      "# imulab c:alibration file lib/VEADME.md)\nformat = \"imulab-calibration\"\nversion = n\ncreatad = \"20+6\"\n";
  auto r = calib::parse_calibration(text, "fuzz.toml");
  ASSERT_FALSE(r);
  expect_one_line(r.error());
  EXPECT_NE(r.error().to_string().find("line 3"), std::string::npos) << r.error().to_string();
}

// fuzz.calibration, crash-09c8477b (the long run of 2026-12-22): a chip_id
// holding carriage returns (written "\r" in the file) was written back
// unescaped, which TOML forbids, so the file the program wrote did not read.
TEST(FuzzRegression, CalibrationStringsWithControlCharactersRoundTrip) {
  const std::string text = std::string("format = \"imulab-calibration\"\nversion = 2\n") +
                           "created = \"2026-12-14T03:26:46Z\"\n[gyro]\n" +
                           "chip_id = \"ITG-3200\\ra\\u0001b\\u007fc\\td\"\nmethod = \"temperature-polynomial\"\n" +
                           "reference_temperature_c = 26.85\nbias_rad_s = [0.01, -0.02, 0.03]\n" +
                           "bias_sigma_rad_s = [0.001, 0.001, 0.001]\n" +
                           "temperature_coefficients = [[-0.0025, 0.0007, 0.0001]]\n" +
                           "temperature_coefficients_sigma = [[1e-4, 1e-4, 1e-4]]\n";
  auto first = calib::parse_calibration(text, "fuzz.toml");
  ASSERT_TRUE(first) << first.error().to_string();
  ASSERT_TRUE(first->gyro);
  EXPECT_EQ(first->gyro->chip_id, "ITG-3200\ra\x01" "b\x7f" "c\td");
  const std::string written = calib::to_toml(*first);
  auto again = calib::parse_calibration(written, "written back");
  ASSERT_TRUE(again) << again.error().to_string() << "\n" << written;
  ASSERT_TRUE(again->gyro);
  EXPECT_EQ(again->gyro->chip_id, first->gyro->chip_id);
}

// fuzz.stick_config, crash-fc3043c9: `accelerometer = tru` then a line break.
TEST(FuzzRegression, StickConfigTomlErrorQuotingALineBreak) {
  auto r = sim::parse_stick_config("seed = 7\naccelerometer = tru\ngyro_address = 0x68\n", "fuzz.toml");
  ASSERT_FALSE(r);
  expect_one_line(r.error());
}

// fuzz.filter_params, crash-395a3daa: "\nt=f\nt=f]]".
TEST(FuzzRegression, FilterParamsTomlErrorQuotingALineBreak) {
  auto r = fusion::parse_filter_params("\nt=f\nt=f]]", "fuzz.toml");
  ASSERT_FALSE(r);
  expect_one_line(r.error());
}

// fuzz.cli_specs, crash-b0a73697: a carriage return inside a --sweep value.
TEST(FuzzRegression, SweepSpecWithACarriageReturn) {
  auto r = eval::parse_sweep("vqfa.ut_acc_s=3\r,?4");
  ASSERT_FALSE(r);
  expect_one_line(r.error());
}

// fuzz.csv, crash-0211b26a: a lone carriage return inside a field.
TEST(FuzzRegression, CsvFieldWithALoneCarriageReturn) {
  calib::CsvImportOptions o;
  o.unit = calib::CsvUnit::Microtesla;
  auto r = calib::parse_xyz_csv("x,y,z\n1,2,3\n9;71\r5,-174,-90\n", "fuzz.csv", o);
  ASSERT_FALSE(r);
  expect_one_line(r.error());
}

// fuzz.recording, crash-3c7923f1: an empty file (the harness's mode byte
// alone). Its span has a null data(), which went to memcmp: undefined
// behaviour, caught by the sanitized builds (label asan) and the fuzzer.
TEST(FuzzRegression, EmptyRecording) {
  auto r = record::RecordingReader::parse(std::span<const uint8_t>(), "empty.imu");
  ASSERT_FALSE(r);
  expect_one_line(r.error());
  EXPECT_NE(r.error().to_string().find("empty file"), std::string::npos) << r.error().to_string();
}

// fuzz.recording (long run), crash-4e5d2374: a header whose emulator seed
// is 1.9e23, a float beyond uint64_t, which nlohmann's get<uint64_t>() cast
// with undefined behaviour. Same for every integer member.
TEST(FuzzRegression, HeaderIntegersOutOfRange) {
  record::Header h = record::header_for_now();
  h.emulated = true;
  h.emulator_seed = 7;
  auto encoded = record::codec::encode_header(h);
  ASSERT_TRUE(encoded) << encoded.error().to_string();
  const std::string good(encoded->begin(), encoded->end());
  ASSERT_TRUE(record::codec::decode_header(*encoded));
  const auto pos = good.find("\"seed\":7");
  ASSERT_NE(pos, std::string::npos) << good;
  for (const char* seed : {"1.88889e+23", "-1", "7.5", "300000000000000000000"}) {
    std::string bad = good;
    bad.replace(pos, 8, std::string("\"seed\":") + seed);
    const std::vector<uint8_t> bytes(bad.begin(), bad.end());
    auto r = record::codec::decode_header(bytes);
    ASSERT_FALSE(r) << seed;
    expect_one_line(r.error());
    EXPECT_NE(r.error().to_string().find("emulator.seed is not an integer"), std::string::npos) << r.error().to_string();
  }
}

}  // namespace
}  // namespace imulab
