#include "devices/adxl345/adxl345.hpp"

#include <cmath>

#include "core/number_list.hpp"
#include "core/units.hpp"
#include "devices/common/raw.hpp"
#include "devices/common/ready.hpp"

namespace imulab::devices::adxl345 {
namespace {

// INT_SOURCE D7 (Tables 32-33): set when new data are available.
constexpr common::ReadyBit kDataReady{addr(Register::INT_SOURCE), "DATA_READY"};

std::array<uint8_t, 3> offset_bytes(const std::array<int8_t, 3>& offsets) {
  return {static_cast<uint8_t>(offsets[0]), static_cast<uint8_t>(offsets[1]), static_cast<uint8_t>(offsets[2])};
}

}  // namespace

// ---- Config → register values ----

uint8_t Config::data_format() const {
  uint8_t v = static_cast<uint8_t>(range);
  if (full_resolution) v |= data_format::kFullRes;
  if (left_justify) v |= data_format::kJustifyLeft;
  if (interrupt_active_low) v |= data_format::kIntInvert;
  return v;  // SPI = 0 (4-wire; irrelevant on I2C), SELF_TEST = 0
}

uint8_t Config::bw_rate() const {
  return static_cast<uint8_t>(static_cast<uint8_t>(rate) | (low_power ? bw_rate::kLowPower : 0));
}

uint8_t Config::power_ctl() const {
  uint8_t v = static_cast<uint8_t>(wakeup);
  if (link) v |= power_ctl::kLink;
  if (auto_sleep) v |= power_ctl::kAutoSleep;
  if (measure) v |= power_ctl::kMeasure;
  if (sleep) v |= power_ctl::kSleep;
  return v;
}

uint8_t Config::fifo_ctl() const {
  uint8_t v = static_cast<uint8_t>(static_cast<uint8_t>(fifo_mode) << fifo_ctl::kModeShift);
  if (fifo_trigger_int2) v |= fifo_ctl::kTriggerInt2;
  return static_cast<uint8_t>(v | (fifo_samples & fifo_ctl::kSamplesMask));
}

// ---- Driver ----

Adxl345::Adxl345(bus::I2cBus& bus, uint16_t address, Clock& clock, Config config)
    : io_(bus, address, "ADXL345", &register_name), clock_(clock), config_(config) {}

double Adxl345::mps2_per_lsb() const { return units::kStandardGravity_mps2 / lsb_per_g(); }

Nanos Adxl345::sample_period() const {
  return config_.sleep ? sleep_period(config_.wakeup) : output_period(config_.rate);
}

Result<Identity> Adxl345::identify() {
  IMULAB_TRY_ASSIGN(const uint8_t id, read_reg(Register::DEVID));
  if (id != kDeviceId) {
    return io_.error(ErrorKind::WrongId, addr(Register::DEVID),
                     "read " + common::hex(id) + ", the ADXL345 holds " + common::hex(kDeviceId));
  }
  return Identity{id};
}

Status Adxl345::initialise() {
  IMULAB_TRY(identify());
  return write_and_verify(config_);
}

Status Adxl345::configure(const Config& config) { return write_and_verify(config); }

std::array<common::CheckedRegister, 9> Adxl345::checked_registers() const {
  const Config& c = config_;
  const auto ofs = offset_bytes(c.offsets);
  return {{{addr(Register::DATA_FORMAT), c.data_format()},
           {addr(Register::BW_RATE), c.bw_rate()},
           {addr(Register::POWER_CTL), c.power_ctl()},
           {addr(Register::OFSX), ofs[0]},
           {addr(Register::OFSY), ofs[1]},
           {addr(Register::OFSZ), ofs[2]},
           {addr(Register::FIFO_CTL), c.fifo_ctl()},
           {addr(Register::INT_MAP), c.interrupt_map},
           {addr(Register::INT_ENABLE), c.interrupt_enable}}};
}

Status Adxl345::write_and_verify(const Config& c) {
  if (c.fifo_samples > fifo_ctl::kSamplesMask) {
    return io_.error(ErrorKind::InvalidArgument, addr(Register::FIFO_CTL), "FIFO samples (watermark) must be 0..31");
  }
  config_ = c;
  overrun_seen_ = false;
  // p. 12: "configure the device in standby mode and then enable
  // measurement mode"; clearing Sleep/Link/AUTO_SLEEP also wants a pass
  // through standby (p. 26).
  IMULAB_TRY(write_reg(Register::POWER_CTL, 0x00));
  IMULAB_TRY(write_reg(Register::DATA_FORMAT, c.data_format()));
  IMULAB_TRY(write_reg(Register::BW_RATE, c.bw_rate()));
  const auto ofs = offset_bytes(c.offsets);
  IMULAB_TRY(io_.write(addr(Register::OFSX), ofs));
  // Bypass first: it empties the FIFO (p. 21), so a new mode starts clean.
  IMULAB_TRY(write_reg(Register::FIFO_CTL, 0x00));
  IMULAB_TRY(write_reg(Register::FIFO_CTL, c.fifo_ctl()));
  // p. 19: map interrupts before enabling them.
  IMULAB_TRY(write_reg(Register::INT_MAP, c.interrupt_map));
  IMULAB_TRY(write_reg(Register::INT_ENABLE, c.interrupt_enable));
  IMULAB_TRY(write_reg(Register::POWER_CTL, c.power_ctl()));

  // Read everything back: a chip that ignored a write is found now, not
  // when the data look wrong.
  const std::array<common::CheckedRegister, 6> readback{{{addr(Register::DATA_FORMAT), c.data_format()},
                                                         {addr(Register::BW_RATE), c.bw_rate()},
                                                         {addr(Register::FIFO_CTL), c.fifo_ctl()},
                                                         {addr(Register::INT_MAP), c.interrupt_map},
                                                         {addr(Register::INT_ENABLE), c.interrupt_enable},
                                                         {addr(Register::POWER_CTL), c.power_ctl()}}};
  IMULAB_TRY(common::verify_registers(io_, readback));
  return verify_offsets(ofs);
}

// OFSX..OFSZ read back in one burst (consecutive registers).
Status Adxl345::verify_offsets(const std::array<uint8_t, 3>& written) {
  std::array<uint8_t, 3> back{};
  IMULAB_TRY(io_.read(addr(Register::OFSX), back));
  if (back != written) {
    return io_.error(ErrorKind::ConfigMismatch, addr(Register::OFSX),
                     "offset registers did not hold the values written");
  }
  return {};
}

Result<uint8_t> Adxl345::read_status() {
  IMULAB_TRY_ASSIGN(const uint8_t s, read_reg(Register::INT_SOURCE));
  // Overrun (D0) stays set until the data are read; remember it once and
  // count it when the data are collected.
  if ((s & interrupt::kOverrun) != 0) overrun_seen_ = true;
  return s;
}

Result<bool> Adxl345::data_ready() {
  IMULAB_TRY_ASSIGN(const uint8_t s, read_status());
  // Test the bit: INT_SOURCE also carries watermark/overrun/tap bits, so a
  // comparison of the whole byte (the thesis's `== 131`) breaks as soon as
  // any of them changes.
  const bool ready = (s & interrupt::kDataReady) != 0;
  if (!ready) ++io_.counters().not_ready;
  return ready;
}

Result<std::array<int16_t, 3>> Adxl345::read_counts(const Format& f) {
  // One transfer for all six bytes: the chip keeps them coherent within a
  // multiple-byte read (p. 27) and pops one FIFO entry per read (p. 21).
  std::array<uint8_t, 6> b{};
  IMULAB_TRY(io_.read(addr(Register::DATAX0), b));
  const int shift = justify_shift(f.range, f.full_res, f.left);
  std::array<int16_t, 3> counts{};
  for (size_t i = 0; i < 3; ++i) {
    const int16_t word = common::le16(b[2 * i], b[2 * i + 1]);
    // Right-justified data is already sign-extended; left-justified data
    // has its MSB at bit 15, an arithmetic shift brings it down.
    counts[i] = static_cast<int16_t>(word >> shift);
  }
  return counts;
}

VectorSample Adxl345::make_sample(const std::array<int16_t, 3>& counts, Nanos t, uint32_t extra_flags) {
  const Format f = format();
  VectorSample s;
  s.t = t;
  s.raw = counts;
  s.flags = extra_flags;
  const double k = mps2_per_lsb();
  const int lo = min_count(f.range, f.full_res);
  const int hi = max_count(f.range, f.full_res);
  DeviceCounters& counters = io_.counters();
  for (size_t i = 0; i < 3; ++i) {
    s.value[static_cast<Eigen::Index>(i)] = counts[i] * k;
    // At the end codes the chip clipped (DATA_FORMAT p. 27: data are
    // clipped to avoid rollover): the true value may be anywhere beyond.
    if (counts[i] <= lo || counts[i] >= hi) s.flags |= common::kSaturatedAxis[i];
  }
  if (overrun_seen_) {
    ++counters.overflows;
    overrun_seen_ = false;
  }
  ++counters.samples;
  if (s.saturated()) ++counters.saturated;
  s.counters = counters;
  return s;
}

Result<std::array<int16_t, 3>> Adxl345::read_counts_if_ready() {
  IMULAB_TRY_ASSIGN(const bool ready, data_ready());
  if (!ready) return common::not_ready(io_, kDataReady);
  return read_counts(format());
}

Result<VectorSample> Adxl345::read() {
  IMULAB_TRY_ASSIGN(const auto counts, read_counts_if_ready());
  return make_sample(counts, clock_.now(), 0);
}

Result<VectorSample> Adxl345::read_when_ready(Nanos timeout) {
  // Back-to-back polls: each is a bus transfer, so time moves (virtually
  // on the emulator).
  return common::poll_until_ready(io_, clock_, kDataReady, timeout, Nanos::zero(), [this] { return read(); });
}

Result<FifoStatus> Adxl345::fifo_status() {
  IMULAB_TRY_ASSIGN(const uint8_t v, read_reg(Register::FIFO_STATUS));
  return FifoStatus{static_cast<uint8_t>(v & fifo_status::kEntriesMask), (v & fifo_status::kFifoTrig) != 0};
}

Result<FifoBatch> Adxl345::drain_fifo() {
  if (config_.fifo_mode == FifoMode::Bypass) {
    return io_.error(ErrorKind::Unsupported, addr(Register::FIFO_CTL), "FIFO is in bypass mode; use read()");
  }
  IMULAB_TRY(read_status());  // only for the overrun bit: samples were lost
  IMULAB_TRY_ASSIGN(const FifoStatus st, fifo_status());
  const Nanos now = clock_.now();
  const Nanos period = sample_period();
  const int n = std::min<int>(st.entries, static_cast<int>(FifoBatch::kCapacity));
  FifoBatch out;
  if (n == 0) {
    ++io_.counters().not_ready;
    return out;
  }
  // The I2C transfers themselves are far longer than the 5 µs the chip
  // needs between FIFO pops (p. 21), so no explicit delay.
  for (int i = 0; i < n; ++i) {
    IMULAB_TRY_ASSIGN(const auto counts, read_counts(format()));
    // Oldest first; the newest entry is taken as "now" (when FIFO_STATUS
    // was read), every older one one output period earlier.
    out.push_back(make_sample(counts, now - period * (n - 1 - i), kFromFifo));
  }
  return out;
}

Status Adxl345::check_next_config_register() {
  // A register that lost its value means the chip was reset or browned out
  // (all registers return to Table 19's reset values): write everything again.
  return recheck_.check_next(io_, checked_registers(), [this] { return initialise(); });
}

Status Adxl345::set_offsets(std::array<int8_t, 3> offsets) {
  const auto ofs = offset_bytes(offsets);
  config_.offsets = offsets;  // what the config re-check expects from now on
  IMULAB_TRY(io_.write(addr(Register::OFSX), ofs));
  return verify_offsets(ofs);
}

Result<std::array<int8_t, 3>> Adxl345::offsets() {
  std::array<uint8_t, 3> b{};
  IMULAB_TRY(io_.read(addr(Register::OFSX), b));
  return std::array<int8_t, 3>{static_cast<int8_t>(b[0]), static_cast<int8_t>(b[1]), static_cast<int8_t>(b[2])};
}

// ---- Self-test (p. 22 and "Using Self-Test", p. 31) ----

Result<std::array<double, 3>> Adxl345::average_counts(int discard, int n, Nanos per_sample_timeout) {
  std::array<double, 3> sum{};
  for (int i = 0; i < discard + n; ++i) {
    IMULAB_TRY_ASSIGN(const auto c, common::poll_until_ready(io_, clock_, kDataReady, per_sample_timeout, Nanos::zero(),
                                                             [this] { return read_counts_if_ready(); }, "self-test"));
    if (i < discard) continue;
    for (size_t a = 0; a < 3; ++a) sum[a] += c[a];
  }
  for (auto& s : sum) s /= n;
  return sum;
}

Status Adxl345::run_self_test(SelfTestResult& out) {
  // p. 31: 100..800 Hz or 3200 Hz, LOW_POWER = 0, and full resolution
  // ±16 g "to ensure that there is sufficient dynamic range for the entire
  // self-test shift". 100 Hz is inside that set and inside what 100 kHz
  // I2C sustains (p. 17: at most 200 Hz).
  Config t = config_;
  t.range = Range::G16;
  t.full_resolution = true;
  t.left_justify = false;
  t.rate = Rate::Hz100;
  t.low_power = false;
  t.fifo_mode = FifoMode::Bypass;
  t.measure = true;
  t.sleep = false;
  t.link = false;
  t.auto_sleep = false;
  IMULAB_TRY(write_and_verify(t));

  const Nanos timeout = output_period(t.rate) * 10 + kTurnOnExtra;
  const int n = kSelfTestAverageSamples;
  // The first samples after turn-on and after toggling SELF_TEST are
  // discarded: the output needs 4 τ to settle (Table 1 note 6).
  IMULAB_TRY_ASSIGN(out.off_lsb, average_counts(kSelfTestSettleSamples, n, timeout));
  IMULAB_TRY(write_reg(Register::DATA_FORMAT, static_cast<uint8_t>(t.data_format() | data_format::kSelfTest)));
  IMULAB_TRY_ASSIGN(out.on_lsb, average_counts(kSelfTestSettleSamples, n, timeout));
  IMULAB_TRY(write_reg(Register::DATA_FORMAT, t.data_format()));

  out.range = t.range;
  out.full_resolution = t.full_resolution;
  out.rate = t.rate;
  out.samples_averaged = n;
  // Full resolution is 256 LSB/g like ±2 g 10-bit, so Table 15 applies,
  // scaled by Table 14 for the supply.
  out.limits = self_test_limits(t.range, t.full_resolution, t.supply);
  out.passed = true;
  out.minimum_met = true;
  for (size_t a = 0; a < 3; ++a) {
    out.change_lsb[a] = out.on_lsb[a] - out.off_lsb[a];
    const AxisLimits& l = out.limits[a];
    out.within_limits[a] = out.change_lsb[a] >= l.min && out.change_lsb[a] <= l.max;
    out.passed = out.passed && out.within_limits[a];
    // The limit nearer zero is the minimum magnitude (Y is negative).
    const double min_magnitude = l.min > 0 ? l.min : -l.max;
    const bool right_sign = l.min > 0 ? out.change_lsb[a] > 0 : out.change_lsb[a] < 0;
    out.minimum_met = out.minimum_met && right_sign && std::abs(out.change_lsb[a]) >= min_magnitude;
  }
  return {};
}

Result<SelfTestResult> Adxl345::self_test() {
  const Config saved = config_;
  SelfTestResult result;
  Status st = run_self_test(result);
  // Restore the user's configuration whatever happened (SELF_TEST off
  // included: write_and_verify rewrites DATA_FORMAT).
  Status restored = write_and_verify(saved);
  if (!st) return std::move(st.error());
  if (!restored) return std::move(restored.error());
  return result;
}

Result<std::array<int8_t, 3>> parse_offsets(const std::string& text) {
  const auto f = split_fields(text);
  std::array<int8_t, 3> out{};
  bool ok = f.size() == 3;
  for (size_t i = 0; ok && i < 3; ++i) {
    const auto v = parse_integer(f[i]);
    ok = v && *v >= -128 && *v <= 127;
    if (ok) out[i] = static_cast<int8_t>(*v);
  }
  if (!ok)
    return make_error(ErrorKind::InvalidArgument,
                      "--accel-offsets '" + text + "' must be X,Y,Z with each a whole number in -128..127 LSB (15.6 mg)");
  return out;
}

}  // namespace imulab::devices::adxl345
