// The recording reader (src/record/reader.cpp, FORMAT.md) on any bytes, and
// what replay does next with a header it accepted: its scenario and its
// calibration, both TOML texts from the file (src/replay, cmd_replay.cpp).
//
// Every block carries a CRC-32 (FORMAT.md §3), so a mutated payload almost
// never gets past the checksum. When the first input byte is odd, the rest
// is taken as a recording whose CRCs the harness recomputes first (preamble
// and every framed block whose length fits), so the fuzzer also reaches the
// block decoders; an even first byte feeds the bytes as they are.
#include <zlib.h>

#include <cstring>
#include <vector>

#include "calib/calibration_file.hpp"
#include "fuzz_common.hpp"
#include "record/reader.hpp"
#include "sim/stick.hpp"

namespace {

uint32_t crc(const uint8_t* p, size_t n) { return static_cast<uint32_t>(crc32(0L, p, static_cast<uInt>(n))); }

void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));  // little-endian (FORMAT.md §1)
}

uint32_t get_u32(const uint8_t* p) {
  return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}

void fix_crcs(std::vector<uint8_t>& b) {
  if (b.size() >= 16) put_u32(&b[12], crc(b.data(), 12));  // preamble: CRC of bytes 0..11
  static const uint8_t kMarker[4] = {'I', 'M', 'B', 'K'};
  size_t i = 16;
  while (i + 24 <= b.size()) {
    if (std::memcmp(&b[i], kMarker, 4) != 0) { ++i; continue; }
    const uint64_t len = get_u32(&b[i + 4]);
    if (i + 24 + len > b.size()) { ++i; continue; }
    put_u32(&b[i + 20 + len], crc(&b[i + 4], 16 + len));  // CRC of length .. payload
    i += 24 + len;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  if (size == 0) return 0;
  std::vector<uint8_t> bytes(data + 1, data + size);
  if (data[0] & 1) fix_crcs(bytes);
  auto r = record::RecordingReader::parse(bytes, "fuzz.imu");
  fuzz::check_result(r);
  if (!r) return 0;
  const auto& rec = *r;
  (void)rec.recovery().to_string();
  for (auto s : {record::SensorId::Accel, record::SensorId::Mag, record::SensorId::Gyro}) (void)rec.samples(s);
  const auto& h = rec.header();
  if (!h.scenario_toml.empty()) fuzz::check_result(sim::parse_stick_config(h.scenario_toml, "header scenario"));
  if (!h.calibration_toml.empty()) fuzz::check_result(calib::parse_calibration(h.calibration_toml, "header calibration"));
  return 0;
}
