// ADXL345 3-axis accelerometer driver (Analog Devices data sheet Rev. G;
// register table in registers.hpp). Runs unchanged on /dev/i2c-N and on
// the emulated sensor stick: it only talks I2cBus.
//
// Output: VectorSample with raw counts (right-justified, sign-extended,
// whatever the configured justification) and value in m/s² (chip axes),
// using the typical sensitivity of Table 1 (256 LSB/g in full resolution,
// 256/128/64/32 LSB/g in 10-bit mode) and g = 9.80665 m/s².
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "bus/i2c_bus.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "devices/adxl345/registers.hpp"
#include "devices/common/chip_io.hpp"
#include "devices/common/config_check.hpp"
#include "devices/sample.hpp"

namespace imulab::devices::adxl345 {

// Register configuration. Defaults are the thesis's (SPEC §1): DATA_FORMAT
// 0x00 (±2 g, 10-bit, right-justified), BW_RATE 0x0A (100 Hz, normal
// power), POWER_CTL 0x08 (Measure), offsets -3, -3, -5, FIFO bypassed.
struct Config {
  Range range = Range::G2;
  bool full_resolution = false;  // false: fixed 10-bit; true: 3.9 mg/LSB (256 LSB/g) at every range
  Rate rate = Rate::Hz100;       // BW_RATE rate code, 0.10 Hz .. 3200 Hz
  bool low_power = false;        // BW_RATE LOW_POWER: less current, more noise (useful 12.5-400 Hz only)
  bool left_justify = false;     // DATA_FORMAT Justify: MSB at bit 15 (the driver decodes both)
  std::array<int8_t, 3> offsets{-3, -3, -5};  // OFSX/OFSY/OFSZ, 15.6 mg/LSB, added by the chip
  FifoMode fifo_mode = FifoMode::Bypass;
  uint8_t fifo_samples = 0;      // FIFO_CTL samples (watermark level), 0..31
  bool fifo_trigger_int2 = false;// FIFO_CTL trigger bit (trigger mode: event on INT2 rather than INT1)
  bool measure = true;           // POWER_CTL Measure (false = standby, no data)
  bool sleep = false;            // POWER_CTL Sleep: sample at `wakeup`, DATA_READY suppressed
  Wakeup wakeup = Wakeup::Hz8;
  bool link = false;             // POWER_CTL Link (activity/inactivity chaining)
  bool auto_sleep = false;       // POWER_CTL AUTO_SLEEP (needs Link)
  uint8_t interrupt_enable = 0;  // INT_ENABLE; the ready/watermark/overrun status bits work without it
  uint8_t interrupt_map = 0;     // INT_MAP (0 → INT1, 1 → INT2 per bit)
  bool interrupt_active_low = false;  // DATA_FORMAT INT_INVERT
  Supply supply = Supply::V3_30; // VS, for the self-test limits (Table 14)

  // The register values this configuration writes.
  uint8_t data_format() const;
  uint8_t bw_rate() const;
  uint8_t power_ctl() const;
  uint8_t fifo_ctl() const;
};

struct Identity {
  uint8_t devid = 0;  // DEVID, 0xE5 on an ADXL345
};

// What one drain of the FIFO returns, oldest first: fixed capacity, so the
// acquisition loop never allocates (33 = the 32 FIFO entries plus the one
// held in the output registers, p. 21).
class FifoBatch {
 public:
  static constexpr size_t kCapacity = 33;
  size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  const VectorSample& operator[](size_t i) const { return samples_[i]; }
  const VectorSample& front() const { return samples_[0]; }
  const VectorSample& back() const { return samples_[count_ - 1]; }
  const VectorSample* begin() const { return samples_.data(); }
  const VectorSample* end() const { return samples_.data() + count_; }
  void push_back(const VectorSample& s) { samples_[count_++] = s; }

 private:
  std::array<VectorSample, kCapacity> samples_{};
  size_t count_ = 0;
};

struct FifoStatus {
  uint8_t entries = 0;     // samples stored (FIFO_STATUS D5:D0)
  bool triggered = false;  // FIFO_TRIG
};

// Result of the datasheet self-test (p. 31): average with SELF_TEST off,
// then on; the change in LSB compared with Tables 15-18 × Table 14.
struct SelfTestResult {
  std::array<double, 3> off_lsb{};     // mean output, SELF_TEST = 0
  std::array<double, 3> on_lsb{};      // mean output, SELF_TEST = 1
  std::array<double, 3> change_lsb{};  // on - off
  SelfTestLimits limits{};             // min/max of the change, LSB, for the test's range/resolution/supply
  std::array<bool, 3> within_limits{};
  bool passed = false;                 // every axis within [min, max]
  // p. 31: "a part is considered to pass if the minimum magnitude of change
  // is achieved"; exceeding the maximum is not necessarily a failure.
  bool minimum_met = false;
  Range range = Range::G16;            // configuration the test ran in
  bool full_resolution = true;
  Rate rate = Rate::Hz100;
  int samples_averaged = 0;
};

class Adxl345 {
 public:
  Adxl345(bus::I2cBus& bus, uint16_t address, Clock& clock, Config config = {});

  // Reads DEVID; WrongId if it is not 0xE5.
  Result<Identity> identify();
  // identify(), then write the configuration (standby first, Measure last,
  // p. 12) and read every register back.
  Status initialise();
  // Write and verify a new configuration (no identify).
  Status configure(const Config& config);

  // INT_SOURCE DATA_READY bit (D7); never the whole byte.
  Result<bool> data_ready();
  // One sample: DATA_READY check, then DATAX0..DATAZ1 in ONE 6-byte burst
  // (p. 27 recommends a multiple-byte read so the axes belong together).
  // NotReady if the chip has no new data. In FIFO modes this pops the
  // oldest entry (use drain_fifo() for correct time stamps).
  Result<VectorSample> read();
  // Poll DATA_READY (each poll costs bus time) until set, then read; Timeout
  // if nothing arrives within `timeout`.
  Result<VectorSample> read_when_ready(Nanos timeout);
  // FIFO/stream/trigger modes: reads INT_SOURCE (overrun) and FIFO_STATUS,
  // then that many 6-byte bursts, oldest first. Time stamps are back-dated
  // one output period per entry from now (newest = now); flag kFromFifo.
  Result<FifoBatch> drain_fifo();
  Result<FifoStatus> fifo_status();

  // PX4-style: re-read ONE configuration register (round robin) and compare
  // with what was written; on mismatch (reset, brown-out) count it,
  // re-initialise and count a reconfiguration.
  Status check_next_config_register();

  // Datasheet self-test (p. 31), run at 100 Hz, normal power, full
  // resolution ±16 g, FIFO bypassed; the configuration is restored after.
  Result<SelfTestResult> self_test();

  Status set_offsets(std::array<int8_t, 3> offsets);
  Result<std::array<int8_t, 3>> offsets();

  const Config& config() const { return config_; }
  const DeviceCounters& counters() const { return io_.counters(); }
  const std::string& device_name() const { return io_.device_name(); }
  double lsb_per_g() const { return adxl345::lsb_per_g(config_.range, config_.full_resolution); }
  double mps2_per_lsb() const;
  // The interval between samples the chip is configured for (the wakeup
  // period in sleep mode).
  Nanos sample_period() const;

 private:
  struct Format {
    Range range;
    bool full_res;
    bool left;
  };
  Format format() const { return {config_.range, config_.full_resolution, config_.left_justify}; }
  Status write_and_verify(const Config& c);
  Status verify_offsets(const std::array<uint8_t, 3>& written);
  Result<uint8_t> read_reg(Register r) { return io_.read_u8(addr(r)); }
  Status write_reg(Register r, uint8_t v) { return io_.write_u8(addr(r), v); }
  Result<uint8_t> read_status();  // INT_SOURCE, remembering overrun
  Result<std::array<int16_t, 3>> read_counts(const Format& f);
  // NotReady unless DATA_READY, else read_counts(): one poll of the chip.
  Result<std::array<int16_t, 3>> read_counts_if_ready();
  VectorSample make_sample(const std::array<int16_t, 3>& counts, Nanos t, uint32_t extra_flags);
  Result<std::array<double, 3>> average_counts(int discard, int n, Nanos per_sample_timeout);
  Status run_self_test(SelfTestResult& out);
  // The registers check_next_config_register() re-reads, in its order.
  std::array<common::CheckedRegister, 9> checked_registers() const;

  common::ChipIo io_;
  Clock& clock_;
  Config config_;
  common::ConfigRecheck recheck_;
  bool overrun_seen_ = false;
};

// imulab's --accel-offsets X,Y,Z: the OFSX, OFSY, OFSZ register values
// (0x1E-0x20), whole LSB of 15.6 mg, each an 8-bit two's complement number,
// -128..127 (datasheet, register 0x1E to 0x20). Errors: one line naming
// --accel-offsets, quoting the text and saying what is wrong.
Result<std::array<int8_t, 3>> parse_offsets(const std::string& text);

}  // namespace imulab::devices::adxl345
