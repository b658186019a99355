#include "record/codec.hpp"

#include <limits>
#include <type_traits>

#include <zlib.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

namespace imulab::record::codec {
namespace {

// Little-endian, byte by byte: the file reads the same on any host.
void put_u8(std::vector<uint8_t>& o, uint8_t v) { o.push_back(v); }
void put_u16(std::vector<uint8_t>& o, uint16_t v) {
  o.push_back(static_cast<uint8_t>(v));
  o.push_back(static_cast<uint8_t>(v >> 8));
}
void put_u32(std::vector<uint8_t>& o, uint32_t v) {
  for (int i = 0; i < 4; ++i) o.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<uint8_t>& o, uint64_t v) {
  for (int i = 0; i < 8; ++i) o.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_f64(std::vector<uint8_t>& o, double v) { put_u64(o, std::bit_cast<uint64_t>(v)); }

uint16_t get_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint32_t get_u32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
uint64_t get_u64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
double get_f64(const uint8_t* p) { return std::bit_cast<double>(get_u64(p)); }

std::array<uint64_t, kCounterFields> counter_array(const devices::DeviceCounters& c) {
  return {c.samples, c.bus_errors, c.not_ready, c.saturated, c.overflows, c.config_checks, c.config_mismatches,
          c.reconfigurations};
}
devices::DeviceCounters counters_from(const std::array<uint64_t, kCounterFields>& a) {
  devices::DeviceCounters c;
  c.samples = a[0];
  c.bus_errors = a[1];
  c.not_ready = a[2];
  c.saturated = a[3];
  c.overflows = a[4];
  c.config_checks = a[5];
  c.config_mismatches = a[6];
  c.reconfigurations = a[7];
  return c;
}

Error bad_payload(std::string what) { return make_error(ErrorKind::Parse, std::move(what)); }

}  // namespace

uint32_t crc32(std::span<const uint8_t> bytes) {
  uLong c = ::crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths; feed in pieces so a span over 4 GiB is right too.
  size_t done = 0;
  while (done < bytes.size()) {
    const size_t n = std::min<size_t>(bytes.size() - done, 1u << 30);
    c = ::crc32(c, bytes.data() + done, static_cast<uInt>(n));
    done += n;
  }
  return static_cast<uint32_t>(c);
}

std::array<uint8_t, kPreambleSize> encode_preamble(uint16_t major, uint16_t minor) {
  std::vector<uint8_t> v(kMagic.begin(), kMagic.end());
  put_u16(v, major);
  put_u16(v, minor);
  put_u32(v, crc32(std::span<const uint8_t>(v.data(), 12)));
  std::array<uint8_t, kPreambleSize> out{};
  std::memcpy(out.data(), v.data(), kPreambleSize);
  return out;
}

void append_block(std::vector<uint8_t>& out, BlockType type, uint64_t seq, std::span<const uint8_t> payload) {
  const size_t start = out.size();
  out.insert(out.end(), kBlockMarker.begin(), kBlockMarker.end());
  put_u32(out, static_cast<uint32_t>(payload.size()));
  put_u16(out, static_cast<uint16_t>(type));
  put_u16(out, 0);
  put_u64(out, seq);
  out.insert(out.end(), payload.begin(), payload.end());
  const uint32_t c = crc32(std::span<const uint8_t>(out.data() + start + 4, out.size() - start - 4));
  put_u32(out, c);
}

BlockParse parse_block(std::span<const uint8_t> file, size_t offset) {
  BlockParse r;
  const size_t left = offset < file.size() ? file.size() - offset : 0;
  const uint8_t* p = file.data() + offset;
  if (left < kBlockMarker.size()) {
    // Nothing or a partial marker at the end of the file: a cut frame header.
    r.status = BlockStatus::ShortHeader;
    if (left > 0 && std::memcmp(p, kBlockMarker.data(), left) != 0) r.status = BlockStatus::NoMarker;
    return r;
  }
  if (std::memcmp(p, kBlockMarker.data(), kBlockMarker.size()) != 0) {
    r.status = BlockStatus::NoMarker;
    return r;
  }
  if (left < kBlockHeaderSize) {
    r.status = BlockStatus::ShortHeader;
    return r;
  }
  r.length = get_u32(p + 4);
  if (r.length > kMaxPayload) {
    r.status = BlockStatus::BadLength;
    return r;
  }
  const size_t total = kBlockOverhead + r.length;
  if (left < total) {
    r.status = BlockStatus::Truncated;
    return r;
  }
  r.stored_crc = get_u32(p + kBlockHeaderSize + r.length);
  r.computed_crc = crc32(std::span<const uint8_t>(p + 4, kBlockHeaderSize - 4 + r.length));
  if (r.stored_crc != r.computed_crc) {
    r.status = BlockStatus::BadCrc;
    return r;
  }
  r.status = BlockStatus::Ok;
  r.block.type = get_u16(p + 8);
  r.block.flags = get_u16(p + 10);
  r.block.seq = get_u64(p + 12);
  r.block.payload = std::span<const uint8_t>(p + kBlockHeaderSize, r.length);
  r.block.size = total;
  return r;
}

// ---------------------------------------------------------------- header

Result<std::vector<uint8_t>> encode_header(const Header& h) {
  using nlohmann::json;
  json j;
  j["format"] = "imulab-recording";
  j["software_version"] = h.software_version;
  j["host_name"] = h.host_name;
  j["start_time_utc"] = h.start_time_utc;
  j["start_monotonic_ns"] = h.start_monotonic_ns;
  j["calibration"] = {{"id", h.calibration_id}, {"toml", h.calibration_toml}};
  if (h.emulated) {
    j["emulator"] = {{"seed", h.emulator_seed}, {"scenario_toml", h.scenario_toml}};
  } else {
    j["emulator"] = nullptr;
  }
  json chips = json::array();
  for (const ChipInfo& c : h.chips) {
    for (double v : c.lsb_per_unit)
      if (!std::isfinite(v) || v <= 0)
        return make_error(ErrorKind::InvalidArgument,
                          std::string("header: ") + sensor_name(c.sensor) + " lsb_per_unit must be finite and > 0");
    if (!std::isfinite(c.output_rate_hz) || c.output_rate_hz < 0)
      return make_error(ErrorKind::InvalidArgument,
                        std::string("header: ") + sensor_name(c.sensor) + " output_rate_hz must be finite and >= 0");
    json regs = json::array();
    for (const auto& [a, v] : c.registers) regs.push_back(json::array({a, v}));
    chips.push_back({{"sensor", sensor_name(c.sensor)},
                     {"part", c.part},
                     {"chip_id", c.chip_id},
                     {"bus", c.bus},
                     {"address", c.address},
                     {"unit", sensor_unit(c.sensor)},
                     {"lsb_per_unit", c.lsb_per_unit},
                     {"output_rate_hz", c.output_rate_hz},
                     {"registers", regs}});
  }
  j["chips"] = chips;
  // An array of pairs, not an object: keeps the writer's order and allows
  // a key twice, as the in-memory list does.
  json extra = json::array();
  for (const auto& [k, v] : h.extra) extra.push_back(json::array({k, v}));
  j["extra"] = extra;
  std::string text;
  try {
    text = j.dump(-1, ' ', false, json::error_handler_t::strict);
  } catch (const json::exception& e) {
    return make_error(ErrorKind::InvalidArgument, std::string("header: a text field is not valid UTF-8 (") + e.what() + ")");
  }
  text.push_back('\n');
  if (text.size() > kMaxPayload)
    return make_error(ErrorKind::InvalidArgument, "header: " + std::to_string(text.size()) +
                                                      " bytes of JSON, more than the block limit of 16 MiB");
  return std::vector<uint8_t>(text.begin(), text.end());
}

namespace {

// An integer member read exactly: nlohmann's get<T>() casts a float or an
// out-of-range integer with static_cast, undefined behaviour for a float
// beyond T's range (C++20 [conv.fpint]; UBSan under fuzz/fuzz_recording saw
// 1.9e23 as a seed). A header written by this program holds exact integers.
template <typename T>
T exact_integer(const nlohmann::json& v, const char* member) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<uint64_t>();
    if (u <= static_cast<uint64_t>(std::numeric_limits<T>::max())) return static_cast<T>(u);
  } else if (v.is_number_integer()) {
    const auto i = v.get<int64_t>();
    if (std::is_signed_v<T> ? i >= static_cast<int64_t>(std::numeric_limits<T>::min()) : i >= 0) {
      if (i < 0 || static_cast<uint64_t>(i) <= static_cast<uint64_t>(std::numeric_limits<T>::max())) return static_cast<T>(i);
    }
  }
  throw nlohmann::json::other_error::create(
      501, std::string(member) + " is not an integer in [" + std::to_string(std::numeric_limits<T>::min()) + ", " +
               std::to_string(std::numeric_limits<T>::max()) + "]: " + v.dump(),
      &v);
}

}  // namespace

Result<Header> decode_header(std::span<const uint8_t> payload) {
  using nlohmann::json;
  Header h;
  try {
    const json j = json::parse(payload.begin(), payload.end());
    if (j.value("format", std::string()) != "imulab-recording")
      return bad_payload("header JSON has no \"format\": \"imulab-recording\"");
    h.software_version = j.at("software_version").get<std::string>();
    h.host_name = j.at("host_name").get<std::string>();
    h.start_time_utc = j.at("start_time_utc").get<std::string>();
    h.start_monotonic_ns = exact_integer<int64_t>(j.at("start_monotonic_ns"), "start_monotonic_ns");
    h.calibration_id = j.at("calibration").at("id").get<std::string>();
    h.calibration_toml = j.at("calibration").at("toml").get<std::string>();
    const json& emu = j.at("emulator");
    if (!emu.is_null()) {
      h.emulated = true;
      h.emulator_seed = exact_integer<uint64_t>(emu.at("seed"), "emulator.seed");
      h.scenario_toml = emu.at("scenario_toml").get<std::string>();
    }
    for (const json& c : j.at("chips")) {
      ChipInfo chip;
      const std::string name = c.at("sensor").get<std::string>();
      const auto s = sensor_from_name(name);
      if (!s) return bad_payload("header: unknown sensor \"" + name + "\"");
      chip.sensor = *s;
      chip.part = c.at("part").get<std::string>();
      chip.chip_id = c.at("chip_id").get<std::string>();
      chip.bus = c.at("bus").get<std::string>();
      chip.address = exact_integer<uint16_t>(c.at("address"), "chip address");
      chip.lsb_per_unit = c.at("lsb_per_unit").get<std::array<double, 3>>();
      chip.output_rate_hz = c.at("output_rate_hz").get<double>();
      for (const json& r : c.at("registers")) {
        if (!r.is_array() || r.size() != 2) return bad_payload("header: a register entry is not [address, value]");
        chip.registers.emplace_back(exact_integer<uint8_t>(r.at(0), "register address"),
                                    exact_integer<uint8_t>(r.at(1), "register value"));
      }
      h.chips.push_back(std::move(chip));
    }
    for (const json& e : j.at("extra")) {
      if (!e.is_array() || e.size() != 2) return bad_payload("header: an extra entry is not [key, value]");
      h.extra.emplace_back(e.at(0).get<std::string>(), e.at(1).get<std::string>());
    }
  } catch (const json::exception& e) {
    return bad_payload(std::string("header JSON: ") + e.what());
  }
  return h;
}

// ---------------------------------------------------------------- samples

void SampleBatchEncoder::clear() {
  bytes_.assign(4, 0);
  count_ = 0;
  last_ = {};
}

void SampleBatchEncoder::add(const SampleRecord& s) {
  const auto& v = s.sample;
  const size_t idx = sensor_index(s.sensor);
  const auto now = counter_array(v.counters);
  uint8_t mask = kAllCounters;
  if (last_[idx]) {
    const auto before = counter_array(*last_[idx]);
    mask = 0;
    for (size_t i = 0; i < kCounterFields; ++i)
      if (now[i] != before[i]) mask = static_cast<uint8_t>(mask | (1u << i));
  }
  last_[idx] = v.counters;
  put_u8(bytes_, static_cast<uint8_t>(s.sensor));
  put_u8(bytes_, s.temperature_c ? kHasTemperature : 0);
  put_u8(bytes_, mask);
  put_u8(bytes_, 0);
  put_u32(bytes_, v.flags);
  put_u64(bytes_, static_cast<uint64_t>(v.t.count()));
  for (int16_t r : v.raw) put_u16(bytes_, static_cast<uint16_t>(r));
  for (int i = 0; i < 3; ++i) put_f64(bytes_, v.value[i]);
  if (s.temperature_c) put_f64(bytes_, *s.temperature_c);
  for (size_t i = 0; i < kCounterFields; ++i)
    if ((mask >> i) & 1u) put_u64(bytes_, now[i]);
  ++count_;
}

std::span<const uint8_t> SampleBatchEncoder::payload() {
  for (int i = 0; i < 4; ++i) bytes_[static_cast<size_t>(i)] = static_cast<uint8_t>(count_ >> (8 * i));
  return bytes_;
}

Status decode_samples(std::span<const uint8_t> payload, std::vector<SampleRecord>& out) {
  if (payload.size() < 4) return bad_payload("sample block shorter than its 4-byte count");
  const uint32_t n = get_u32(payload.data());
  std::vector<SampleRecord> got;
  got.reserve(std::min<size_t>(n, payload.size() / kSampleFixedSize));
  std::array<std::optional<std::array<uint64_t, kCounterFields>>, 3> last{};
  size_t pos = 4;
  for (uint32_t k = 0; k < n; ++k) {
    const std::string where = "sample " + std::to_string(k) + " of " + std::to_string(n);
    if (payload.size() - pos < kSampleFixedSize) return bad_payload(where + " runs past the block's end");
    const uint8_t* p = payload.data() + pos;
    SampleRecord s;
    const auto sensor = sensor_from_byte(p[0]);
    if (!sensor) return bad_payload(where + ": unknown sensor id " + std::to_string(p[0]));
    s.sensor = *sensor;
    const uint8_t present = p[1], mask = p[2];
    if ((present & ~kHasTemperature) != 0 || p[3] != 0)
      return bad_payload(where + ": reserved bits set");
    s.sample.flags = get_u32(p + 4);
    s.sample.t = Nanos(static_cast<int64_t>(get_u64(p + 8)));
    for (size_t i = 0; i < 3; ++i) s.sample.raw[i] = static_cast<int16_t>(get_u16(p + 16 + 2 * i));
    for (int i = 0; i < 3; ++i) s.sample.value[i] = get_f64(p + 22 + 8 * i);
    pos += kSampleFixedSize;
    const size_t optional_bytes = ((present & kHasTemperature) ? 8u : 0u) + 8u * static_cast<size_t>(std::popcount(mask));
    if (payload.size() - pos < optional_bytes) return bad_payload(where + " runs past the block's end");
    if (present & kHasTemperature) {
      s.temperature_c = get_f64(payload.data() + pos);
      pos += 8;
    }
    const size_t idx = sensor_index(s.sensor);
    if (!last[idx] && mask != kAllCounters)
      return bad_payload(where + ": first " + sensor_name(s.sensor) + " record of the block lacks its counters");
    std::array<uint64_t, kCounterFields> c = last[idx] ? *last[idx] : std::array<uint64_t, kCounterFields>{};
    for (size_t i = 0; i < kCounterFields; ++i) {
      if ((mask >> i) & 1u) {
        c[i] = get_u64(payload.data() + pos);
        pos += 8;
      }
    }
    last[idx] = c;
    s.sample.counters = counters_from(c);
    if (auto st = validate(s); !st.ok()) return bad_payload(where + ": " + st.error().message);
    got.push_back(std::move(s));
  }
  if (pos != payload.size())
    return bad_payload(std::to_string(payload.size() - pos) + " bytes after the last of " + std::to_string(n) +
                       " samples");
  out.insert(out.end(), std::make_move_iterator(got.begin()), std::make_move_iterator(got.end()));
  return {};
}

// ---------------------------------------------------------------- end

std::vector<uint8_t> encode_end(const EndSummary& e) {
  std::vector<uint8_t> v;
  put_u64(v, e.data_blocks);
  put_u64(v, e.samples_total);
  for (uint64_t n : e.samples_by_sensor) put_u64(v, n);
  put_u64(v, static_cast<uint64_t>(e.first_t_ns));
  put_u64(v, static_cast<uint64_t>(e.last_t_ns));
  return v;
}

Result<EndSummary> decode_end(std::span<const uint8_t> payload) {
  if (payload.size() != kEndPayloadSize)
    return bad_payload("end block payload is " + std::to_string(payload.size()) + " bytes, not " +
                       std::to_string(kEndPayloadSize));
  EndSummary e;
  const uint8_t* p = payload.data();
  e.data_blocks = get_u64(p);
  e.samples_total = get_u64(p + 8);
  for (size_t i = 0; i < 3; ++i) e.samples_by_sensor[i] = get_u64(p + 16 + 8 * i);
  e.first_t_ns = static_cast<int64_t>(get_u64(p + 40));
  e.last_t_ns = static_cast<int64_t>(get_u64(p + 48));
  return e;
}

}  // namespace imulab::record::codec
