// ADXL345 unit tests: register table, driver features, emulator behaviour.
// Expected values come from the data sheet (Rev. G), cited per test.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <vector>

#include "adxl345_rig.hpp"

using namespace imulab;
using namespace imulab::test;
using namespace std::chrono_literals;
using adxl::Register;

namespace {

uint8_t read_reg(Adxl345Rig& rig, Register r) {
  auto v = rig.raw.read_u8(A(r));
  EXPECT_TRUE(v.ok());
  return v.ok() ? *v : 0;
}

// An input whose value is the time in seconds on every axis, so each
// converted sample is identifiable (in g: t × scale).
class RampInput final : public emulator::VectorInput {
 public:
  explicit RampInput(double g_per_s) : g_per_s_(g_per_s) {}
  Vec3 sample(Nanos t, double) override {
    const double v = to_seconds(t) * g_per_s_ * kG;
    return Vec3(v, v, v);
  }

 private:
  double g_per_s_;
};

}  // namespace

// ---- Register table (Table 19) ----

TEST(Adxl345Registers, PowerOnResetValuesFollowTable19) {
  Adxl345Rig rig;
  // Table 19: DEVID 11100101, BW_RATE 00001010, INT_SOURCE 00000010, all
  // others 0.
  EXPECT_EQ(read_reg(rig, Register::DEVID), 0xE5);
  EXPECT_EQ(read_reg(rig, Register::BW_RATE), 0x0A);
  EXPECT_EQ(read_reg(rig, Register::INT_SOURCE), 0x02);
  for (uint8_t r = 0x1D; r <= 0x39; ++r) {
    if (r == 0x2C || r == 0x30) continue;
    EXPECT_EQ(rig.raw.read_u8(r).value(), 0x00) << "register 0x" << std::hex << int(r);
  }
  // Reserved 0x01..0x1C ("do not access") read as 0.
  std::array<uint8_t, 28> reserved{};
  ASSERT_TRUE(rig.raw.read(0x01, reserved).ok());
  for (uint8_t b : reserved) EXPECT_EQ(b, 0);
}

TEST(Adxl345Registers, ResetDeviceRestoresResetValues) {
  Adxl345Rig rig;
  ASSERT_TRUE(rig.dev.initialise().ok());
  EXPECT_EQ(read_reg(rig, Register::POWER_CTL), 0x08);
  ASSERT_TRUE(rig.bus.reset_device(kAddr));
  EXPECT_EQ(read_reg(rig, Register::POWER_CTL), 0x00);
  EXPECT_EQ(read_reg(rig, Register::OFSX), 0x00);
  EXPECT_EQ(read_reg(rig, Register::BW_RATE), 0x0A);
  EXPECT_EQ(read_reg(rig, Register::INT_SOURCE), 0x02);
  EXPECT_FALSE(rig.chip->measuring());
}

TEST(Adxl345Registers, ReadOnlyRegistersIgnoreWrites) {
  Adxl345Rig rig;
  for (Register r : {Register::DEVID, Register::ACT_TAP_STATUS, Register::INT_SOURCE, Register::DATAX0,
                     Register::DATAX1, Register::DATAY0, Register::DATAY1, Register::DATAZ0, Register::DATAZ1,
                     Register::FIFO_STATUS}) {
    const uint8_t before = read_reg(rig, r);
    ASSERT_TRUE(rig.raw.write_u8(A(r), 0x5A).ok());
    EXPECT_EQ(read_reg(rig, r), before) << adxl::register_name(A(r));
  }
}

TEST(Adxl345Registers, FixedZeroBitsCannotBeWritten) {
  Adxl345Rig rig;
  // Table 25 BW_RATE D7:D5 = 0; Table 26 POWER_CTL D7:D6 = 0; Table 34
  // DATA_FORMAT D4 = 0; Table 23 TAP_AXES D7:D4 = 0.
  ASSERT_TRUE(rig.raw.write_u8(A(Register::BW_RATE), 0xFF).ok());
  EXPECT_EQ(read_reg(rig, Register::BW_RATE), 0x1F);
  ASSERT_TRUE(rig.raw.write_u8(A(Register::POWER_CTL), 0xF0).ok());
  EXPECT_EQ(read_reg(rig, Register::POWER_CTL), 0x30);
  ASSERT_TRUE(rig.raw.write_u8(A(Register::DATA_FORMAT), 0xFF).ok());
  EXPECT_EQ(read_reg(rig, Register::DATA_FORMAT), 0xEF);
  ASSERT_TRUE(rig.raw.write_u8(A(Register::TAP_AXES), 0xFF).ok());
  EXPECT_EQ(read_reg(rig, Register::TAP_AXES), 0x0F);
}

TEST(Adxl345Registers, TapActivityFreeFallRegistersAreStoredReadWrite) {
  Adxl345Rig rig;
  for (Register r : {Register::THRESH_TAP, Register::DUR, Register::LATENT, Register::WINDOW,
                     Register::THRESH_ACT, Register::THRESH_INACT, Register::TIME_INACT,
                     Register::ACT_INACT_CTL, Register::THRESH_FF, Register::TIME_FF, Register::INT_ENABLE,
                     Register::INT_MAP}) {
    ASSERT_TRUE(rig.raw.write_u8(A(r), 0xA5).ok());
    EXPECT_EQ(read_reg(rig, r), 0xA5) << adxl::register_name(A(r));
  }
}

TEST(Adxl345Registers, NamesAndScaleTables) {
  EXPECT_STREQ(adxl::register_name(0x32), "DATAX0");
  EXPECT_STREQ(adxl::register_name(0x31), "DATA_FORMAT");
  EXPECT_EQ(adxl::register_name(0x05), nullptr);
  // Table 7: rate codes 0x0..0xF are 0.10 .. 3200 Hz, each twice the one below.
  EXPECT_DOUBLE_EQ(adxl::output_rate_hz(adxl::Rate::Hz3200), 3200.0);
  EXPECT_DOUBLE_EQ(adxl::output_rate_hz(adxl::Rate::Hz100), 100.0);
  EXPECT_DOUBLE_EQ(adxl::output_rate_hz(adxl::Rate::Hz12_5), 12.5);
  EXPECT_NEAR(adxl::output_rate_hz(adxl::Rate::Hz0_10), 0.10, 0.003);
  EXPECT_NEAR(adxl::output_rate_hz(adxl::Rate::Hz3_13), 3.13, 0.005);
  EXPECT_DOUBLE_EQ(adxl::bandwidth_hz(adxl::Rate::Hz100), 50.0);
  // Table 1: 256/128/64/32 LSB/g in 10-bit mode, 256 LSB/g full resolution.
  EXPECT_EQ(adxl::lsb_per_g(adxl::Range::G2, false), 256.0);
  EXPECT_EQ(adxl::lsb_per_g(adxl::Range::G4, false), 128.0);
  EXPECT_EQ(adxl::lsb_per_g(adxl::Range::G8, false), 64.0);
  EXPECT_EQ(adxl::lsb_per_g(adxl::Range::G16, false), 32.0);
  for (auto r : adxl::kAllRanges) EXPECT_EQ(adxl::lsb_per_g(r, true), 256.0);
  // Table 1 output resolution: 10 bits; full-res 10/11/12/13 bits.
  EXPECT_EQ(adxl::resolution_bits(adxl::Range::G16, false), 10);
  EXPECT_EQ(adxl::resolution_bits(adxl::Range::G4, true), 11);
  EXPECT_EQ(adxl::resolution_bits(adxl::Range::G8, true), 12);
  EXPECT_EQ(adxl::resolution_bits(adxl::Range::G16, true), 13);
}

TEST(Adxl345Registers, SelfTestLimitsAreTables15To18ScaledByTable14) {
  using adxl::Range;
  using adxl::Supply;
  auto l = adxl::self_test_limits(Range::G16, false, Supply::V2_50);  // Table 18
  EXPECT_EQ(l[0].min, 6);
  EXPECT_EQ(l[0].max, 67);
  EXPECT_EQ(l[1].min, -67);
  EXPECT_EQ(l[2].max, 110);
  l = adxl::self_test_limits(Range::G4, false, Supply::V2_50);  // Table 16
  EXPECT_EQ(l[2].min, 38);
  l = adxl::self_test_limits(Range::G16, true, Supply::V2_50);  // full res → Table 15
  EXPECT_EQ(l[0].min, 50);
  EXPECT_EQ(l[2].max, 875);
  l = adxl::self_test_limits(Range::G16, true, Supply::V3_30);  // × 1.77 (X, Y), × 1.47 (Z)
  EXPECT_DOUBLE_EQ(l[0].min, 50 * 1.77);
  EXPECT_DOUBLE_EQ(l[1].min, -540 * 1.77);
  EXPECT_DOUBLE_EQ(l[2].max, 875 * 1.47);
}

// ---- Configuration ----

TEST(Adxl345Config, ThesisDefaults) {
  const adxl::Config c;
  EXPECT_EQ(c.data_format(), 0x00);  // ±2 g, 10-bit, right-justified (SPEC §1)
  EXPECT_EQ(c.bw_rate(), 0x0A);      // 100 Hz
  EXPECT_EQ(c.power_ctl(), 0x08);    // Measure
  EXPECT_EQ(c.fifo_ctl(), 0x00);     // bypass
  EXPECT_EQ(c.offsets, (std::array<int8_t, 3>{-3, -3, -5}));
}

TEST(Adxl345Config, ExpressesEveryFieldOfTheRegisters) {
  adxl::Config c;
  c.range = adxl::Range::G16;
  c.full_resolution = true;
  c.left_justify = true;
  c.interrupt_active_low = true;
  EXPECT_EQ(c.data_format(), 0x2F);
  for (auto r : adxl::kAllRates) {
    c.rate = r;
    c.low_power = false;
    EXPECT_EQ(c.bw_rate(), static_cast<uint8_t>(r));
    c.low_power = true;
    EXPECT_EQ(c.bw_rate(), static_cast<uint8_t>(0x10 | static_cast<uint8_t>(r)));
  }
  c.sleep = true;
  c.wakeup = adxl::Wakeup::Hz1;
  c.link = true;
  c.auto_sleep = true;
  EXPECT_EQ(c.power_ctl(), 0x3F);
  c.fifo_mode = adxl::FifoMode::Stream;
  c.fifo_samples = 16;
  EXPECT_EQ(c.fifo_ctl(), 0x90);
  c.fifo_mode = adxl::FifoMode::Trigger;
  c.fifo_trigger_int2 = true;
  c.fifo_samples = 31;
  EXPECT_EQ(c.fifo_ctl(), 0xFF);
}

TEST(Adxl345Driver, InitialiseWritesThesisConfiguration) {
  Adxl345Rig rig;
  ASSERT_TRUE(rig.dev.initialise().ok());
  EXPECT_EQ(rig.chip->peek(A(Register::DATA_FORMAT)), 0x00);
  EXPECT_EQ(rig.chip->peek(A(Register::BW_RATE)), 0x0A);
  EXPECT_EQ(rig.chip->peek(A(Register::POWER_CTL)), 0x08);
  EXPECT_EQ(rig.chip->peek(A(Register::OFSX)), 0xFD);  // -3
  EXPECT_EQ(rig.chip->peek(A(Register::OFSY)), 0xFD);  // -3
  EXPECT_EQ(rig.chip->peek(A(Register::OFSZ)), 0xFB);  // -5
  EXPECT_EQ(rig.chip->peek(A(Register::FIFO_CTL)), 0x00);
  EXPECT_TRUE(rig.chip->measuring());
}

TEST(Adxl345Driver, RejectsWatermarkAboveFifoCtlField) {
  adxl::Config c;
  c.fifo_samples = 32;
  Adxl345Rig rig(c);
  auto st = rig.dev.initialise();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().kind, ErrorKind::InvalidArgument);
}

// ---- Identification ----

TEST(Adxl345Driver, IdentifyReadsDevid) {
  Adxl345Rig rig;
  auto id = rig.dev.identify();
  ASSERT_TRUE(id.ok());
  EXPECT_EQ(id->devid, 0xE5);
}

TEST(Adxl345Driver, WrongIdNamesWhatWasRead) {
  Adxl345Rig rig;
  rig.chip->poke(A(Register::DEVID), 0x00);  // e.g. another chip answering at 0x53
  auto id = rig.dev.identify();
  ASSERT_FALSE(id.ok());
  EXPECT_EQ(id.error().kind, ErrorKind::WrongId);
  EXPECT_EQ(id.error().device, "ADXL345@0x53");
  EXPECT_EQ(*id.error().reg, 0x00);
  EXPECT_NE(id.error().message.find("0x00"), std::string::npos);
  EXPECT_FALSE(rig.dev.initialise().ok());
}

TEST(Adxl345Driver, CorruptedDevidByteIsWrongId) {
  Adxl345Rig rig;
  rig.faults.add({.kind = bus::FaultRule::Kind::CorruptByte, .address = kAddr, .reg = 0x00, .count = 1,
                  .byte_index = 0, .xor_mask = 0x01});
  auto id = rig.dev.identify();
  ASSERT_FALSE(id.ok());
  EXPECT_EQ(id.error().kind, ErrorKind::WrongId);
  EXPECT_NE(id.error().message.find("0xE4"), std::string::npos);
}

// ---- Data ready ----

TEST(Adxl345Driver, DataReadyTestsTheBitNotTheByte) {
  adxl::Config c = zero_offset_config();
  c.fifo_samples = 8;  // watermark (bit 1) clear in bypass: INT_SOURCE = 0x80, not 131
  Adxl345Rig rig(c);
  ASSERT_TRUE(rig.dev.initialise().ok());
  rig.clock.sleep_for(20ms);
  auto ready = rig.dev.data_ready();
  ASSERT_TRUE(ready.ok());
  EXPECT_TRUE(*ready);
  EXPECT_NE(read_reg(rig, Register::INT_SOURCE), 131);  // the thesis's test would say "not ready"

  // And with watermark + overrun set too (0x83), still just the bit.
  adxl::Config d = zero_offset_config();
  Adxl345Rig rig2(d);
  ASSERT_TRUE(rig2.dev.initialise().ok());
  rig2.clock.sleep_for(50ms);  // several samples unread → overrun
  EXPECT_EQ(read_reg(rig2, Register::INT_SOURCE), 0x83);
  EXPECT_TRUE(*rig2.dev.data_ready());
}

TEST(Adxl345Driver, NotReadyBeforeFirstSampleAndAfterReading) {
  Adxl345Rig rig(zero_offset_config());
  ASSERT_TRUE(rig.dev.initialise().ok());
  auto early = rig.dev.read();
  ASSERT_FALSE(early.ok());
  EXPECT_EQ(early.error().kind, ErrorKind::NotReady);
  EXPECT_EQ(early.error().device, "ADXL345@0x53");
  EXPECT_EQ(*early.error().reg, A(Register::INT_SOURCE));
  EXPECT_EQ(rig.dev.counters().not_ready, 1u);
  auto s = rig.dev.read_when_ready(50ms);
  ASSERT_TRUE(s.ok());
  EXPECT_FALSE(*rig.dev.data_ready());  // cleared by reading the data registers
  EXPECT_FALSE(rig.dev.read().ok());
}

TEST(Adxl345Emulator, FirstSampleAfterTurnOnTime) {
  // Table 1 note 7: turn-on ≈ τ + 1.1 ms; at 100 Hz 11.1 ms.
  Adxl345Rig rig;
  const Nanos on = rig.clock.now();  // the write's START: Measure takes effect there
  ASSERT_TRUE(rig.raw.write_u8(A(Register::POWER_CTL), 0x08).ok());
  rig.clock.sleep_until(on + 10'900us);
  EXPECT_EQ(read_reg(rig, Register::INT_SOURCE) & 0x80, 0);
  rig.clock.sleep_until(on + 11'200us);
  EXPECT_EQ(read_reg(rig, Register::INT_SOURCE) & 0x80, 0x80);
}

TEST(Adxl345Driver, ReadWhenReadyTimesOutInStandby) {
  adxl::Config c;
  c.measure = false;
  Adxl345Rig rig(c);
  ASSERT_TRUE(rig.dev.initialise().ok());
  auto s = rig.dev.read_when_ready(200ms);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::Timeout);
  EXPECT_EQ(*s.error().reg, A(Register::INT_SOURCE));
  EXPECT_GT(rig.dev.counters().not_ready, 10u);
  EXPECT_EQ(rig.chip->samples_converted(), 0u);
}

// ---- Conversion ----

TEST(Adxl345Driver, ReadsOneGOnZInThesisMode) {
  Adxl345Rig rig(zero_offset_config());
  ASSERT_TRUE(rig.dev.initialise().ok());
  auto s = rig.dev.read_when_ready(50ms);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->raw, (std::array<int16_t, 3>{0, 0, 256}));  // 256 LSB/g (Table 1)
  EXPECT_NEAR(s->value.z(), kG, 1e-12);
  EXPECT_EQ(s->flags, 0u);
  EXPECT_EQ(s->counters.samples, 1u);
  EXPECT_EQ(s->t, rig.clock.now());
}

TEST(Adxl345Driver, DefaultOffsetsShiftOutputByDatasheetCounts) {
  // -3 × 15.6 mg = -46.8 mg ≈ -12 LSB, -5 × 15.6 mg = -78 mg ≈ -20 LSB at 256 LSB/g.
  Adxl345Rig rig;  // thesis defaults: offsets -3, -3, -5
  rig.set_g(0.0, 0.0, 1.0);
  ASSERT_TRUE(rig.dev.initialise().ok());
  auto s = rig.dev.read_when_ready(50ms);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->raw, (std::array<int16_t, 3>{-12, -12, 256 - 20}));
  auto o = rig.dev.offsets();
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(*o, (std::array<int8_t, 3>{-3, -3, -5}));
}

TEST(Adxl345Driver, SetOffsetsIsRangeIndependentInG) {
  adxl::Config c = zero_offset_config();
  c.range = adxl::Range::G16;
  c.full_resolution = true;
  Adxl345Rig rig(c);
  rig.set_g(0, 0, 0);
  ASSERT_TRUE(rig.dev.initialise().ok());
  ASSERT_TRUE(rig.dev.set_offsets({10, -10, 127}).ok());
  EXPECT_EQ(*rig.dev.offsets(), (std::array<int8_t, 3>{10, -10, 127}));
  ASSERT_TRUE(rig.dev.read_when_ready(50ms).ok());  // flush a sample converted before the write
  auto s = rig.dev.read_when_ready(50ms);
  ASSERT_TRUE(s.ok());
  // 10 × 15.6 mg = 156 mg = 39.9 LSB at 3.9 mg/LSB; 0x7F = 127 × 15.6 mg ≈ 2 g (p. 24).
  EXPECT_EQ(s->raw[0], 40);
  EXPECT_EQ(s->raw[1], -40);
  EXPECT_EQ(s->raw[2], std::lround(127 * 0.0156 * 256));
  EXPECT_NEAR(s->value.z() / kG, 1.98, 0.01);
  // And the re-check knows about the new offsets: no mismatch.
  for (int i = 0; i < 9; ++i) ASSERT_TRUE(rig.dev.check_next_config_register().ok());
  EXPECT_EQ(rig.dev.counters().config_mismatches, 0u);
}

TEST(Adxl345Driver, LeftJustifiedDataHaveMsbAtBit15) {
  struct Case {
    adxl::Range range;
    bool full;
    uint16_t word_for_1g;  // DATAZ1:DATAZ0
  };
  // 1 g = 256 counts (10-bit ±2 g) << 6 = 0x4000; 10-bit ±16 g: 32 << 6 = 0x0800;
  // full-res ±16 g: 256 << 3 = 0x0800; full-res ±4 g: 256 << 5 = 0x2000 (Figure 50).
  for (Case k : {Case{adxl::Range::G2, false, 0x4000}, Case{adxl::Range::G16, false, 0x0800},
                 Case{adxl::Range::G16, true, 0x0800}, Case{adxl::Range::G4, true, 0x2000}}) {
    adxl::Config c = zero_offset_config();
    c.range = k.range;
    c.full_resolution = k.full;
    c.left_justify = true;
    Adxl345Rig rig(c);
    rig.set_g(-1.0, 0.5, 1.0);
    ASSERT_TRUE(rig.dev.initialise().ok());
    rig.clock.sleep_for(20ms);
    std::array<uint8_t, 6> b{};
    ASSERT_TRUE(rig.raw.read(A(Register::DATAX0), b).ok());
    EXPECT_EQ(b[4] | (b[5] << 8), k.word_for_1g);
    EXPECT_EQ(static_cast<uint16_t>(b[0] | (b[1] << 8)), static_cast<uint16_t>(-k.word_for_1g));
    rig.clock.sleep_for(20ms);
    auto s = rig.dev.read();
    ASSERT_TRUE(s.ok());
    const double lsb = adxl::lsb_per_g(k.range, k.full);
    const int lsb_i = static_cast<int>(lsb);
    EXPECT_EQ(s->raw[0], -lsb_i);
    EXPECT_EQ(s->raw[1], lsb_i / 2);
    EXPECT_EQ(s->raw[2], lsb_i);
    EXPECT_NEAR(s->value.z(), kG, 1e-9);
  }
}

TEST(Adxl345Emulator, RightJustifiedDataAreSignExtended) {
  adxl::Config c = zero_offset_config();
  c.range = adxl::Range::G16;
  c.full_resolution = true;
  Adxl345Rig rig(c);
  rig.set_g(-1.0, 0, 0);
  ASSERT_TRUE(rig.dev.initialise().ok());
  rig.clock.sleep_for(20ms);
  std::array<uint8_t, 2> b{};
  ASSERT_TRUE(rig.raw.read(A(Register::DATAX0), b).ok());
  EXPECT_EQ(b[0] | (b[1] << 8), 0xFF00);  // -256
}

TEST(Adxl345Emulator, UpperDataRatesHaveZeroLsb) {
  // p. 32: at 3200/1600 Hz in full resolution or ±2 g 10-bit the LSB is 0;
  // in 10-bit ±4/8/16 g it stays valid.
  for (bool full : {true, false}) {
    adxl::Config c = zero_offset_config();
    c.rate = adxl::Rate::Hz3200;
    c.full_resolution = full;
    c.range = full ? adxl::Range::G8 : adxl::Range::G4;
    Adxl345Rig rig(c, 400e3);
    rig.set_g(0.0117, 0.0195, 0.0273);  // 3, 5, 7 counts at 256 LSB/g; 1.5, 2.5, 3.5 at 128
    ASSERT_TRUE(rig.dev.initialise().ok());
    auto s = rig.dev.read_when_ready(10ms);
    ASSERT_TRUE(s.ok());
    bool all_even = true;
    for (int16_t r : s->raw) all_even = all_even && (r % 2 == 0);
    EXPECT_EQ(all_even, full) << "full_resolution=" << full;
  }
}

// ---- Burst coherence ----

TEST(Adxl345Emulator, BurstReadIsOneCoherentSample) {
  adxl::Config c = zero_offset_config();
  c.rate = adxl::Rate::Hz3200;
  c.range = adxl::Range::G16;
  c.full_resolution = true;
  // 100 g/s: each 3200 Hz sample differs from the previous by 8 counts.
  Adxl345Rig rig(c, bus::kDefaultBusSpeed_hz, {}, std::make_shared<RampInput>(100.0));
  ASSERT_TRUE(rig.dev.initialise().ok());
  // At 100 kHz one 6-byte read (0.84 ms) spans ~2.7 output periods at
  // 3200 Hz: the burst still returns one sample on all three axes.
  for (int i = 0; i < 20; ++i) {
    rig.clock.sleep_for(1ms);
    auto s = rig.dev.read();
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->raw[0], s->raw[1]);
    EXPECT_EQ(s->raw[1], s->raw[2]);
  }
  // Separate single-byte reads see different samples, which is why the
  // datasheet recommends the multiple-byte read (p. 27).
  rig.clock.sleep_for(1ms);
  const uint8_t x0 = rig.raw.read_u8(A(Register::DATAX0)).value();
  rig.clock.sleep_for(1ms);
  const uint8_t y0 = rig.raw.read_u8(A(Register::DATAY0)).value();
  EXPECT_NE(x0, y0);
}

// ---- Saturation ----

TEST(Adxl345Driver, SaturationFlaggedAtEndCodes) {
  Adxl345Rig rig(zero_offset_config());
  rig.set_g(3.0, -3.0, 1.0);  // beyond ±2 g
  ASSERT_TRUE(rig.dev.initialise().ok());
  auto s = rig.dev.read_when_ready(50ms);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->raw[0], 511);
  EXPECT_EQ(s->raw[1], -512);
  EXPECT_EQ(s->flags & (devices::kSaturatedX | devices::kSaturatedY | devices::kSaturatedZ),
            devices::kSaturatedX | devices::kSaturatedY);
  EXPECT_EQ(s->counters.saturated, 1u);
}

// ---- Overrun, long idle ----

TEST(Adxl345Driver, BypassOverrunIsCounted) {
  // p. 17: at 100 kHz I2C the ODR should not exceed 200 Hz; at 3200 Hz the
  // driver cannot keep up and the chip reports overrun.
  adxl::Config c = zero_offset_config();
  c.rate = adxl::Rate::Hz3200;
  Adxl345Rig rig(c);
  ASSERT_TRUE(rig.dev.initialise().ok());
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(rig.dev.read_when_ready(10ms).ok());
  EXPECT_GE(rig.dev.counters().overflows, 9u);
  EXPECT_EQ(rig.dev.counters().samples, 10u);
}

TEST(Adxl345Emulator, LongIdleConvertsOnlyWhatCanMatter) {
  adxl::Config c = zero_offset_config();
  c.rate = adxl::Rate::Hz3200;
  c.fifo_mode = adxl::FifoMode::Stream;
  Adxl345Rig rig(c);
  ASSERT_TRUE(rig.dev.initialise().ok());
  const uint64_t before = rig.chip->samples_converted();
  rig.clock.sleep_for(std::chrono::hours(24));  // 276 million output periods
  auto st = rig.dev.fifo_status();
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(st->entries, 32);
  EXPECT_LE(rig.chip->samples_converted() - before, 40u);
  auto drained = rig.dev.drain_fifo();
  ASSERT_TRUE(drained.ok());
  EXPECT_EQ(rig.dev.counters().overflows, 1u);
}

// ---- FIFO ----

TEST(Adxl345Fifo, StreamKeepsNewest32AndFlagsOverrun) {
  adxl::Config c = zero_offset_config();
  c.range = adxl::Range::G16;
  c.full_resolution = true;
  c.fifo_mode = adxl::FifoMode::Stream;
  Adxl345Rig rig(c, bus::kDefaultBusSpeed_hz, {}, std::make_shared<RampInput>(1.0));
  ASSERT_TRUE(rig.dev.initialise().ok());
  rig.clock.sleep_for(1s);  // 100 samples at 100 Hz; the FIFO holds the last 32
  const uint8_t src = rig.raw.read_u8(A(Register::INT_SOURCE)).value();
  EXPECT_EQ(src & 0x83, 0x83);  // DATA_READY, watermark (samples 0), overrun
  auto d = rig.dev.drain_fifo();
  ASSERT_TRUE(d.ok());
  ASSERT_GE(d->size(), 32u);
  // The ramp is 1 g/s = 2.56 counts per 10 ms sample: the kept samples are
  // the newest, i.e. ~1 s old at most, oldest first.
  const auto& newest = d->back();
  EXPECT_NEAR(newest.raw[0], 256.0 * to_seconds(rig.clock.now()), 12.0);
  EXPECT_NEAR(d->front().raw[0], newest.raw[0] - 2.56 * (d->size() - 1), 2.0);
  for (const auto& s : *d) EXPECT_TRUE(s.flags & devices::kFromFifo);
  EXPECT_EQ(rig.dev.counters().overflows, 1u);
}

TEST(Adxl345Fifo, FifoModeStopsWhenFullKeepingOldest) {
  adxl::Config c = zero_offset_config();
  c.range = adxl::Range::G16;
  c.full_resolution = true;
  c.fifo_mode = adxl::FifoMode::Fifo;
  Adxl345Rig rig(c, bus::kDefaultBusSpeed_hz, {}, std::make_shared<RampInput>(1.0));
  ASSERT_TRUE(rig.dev.initialise().ok());
  const Nanos start = rig.clock.now();
  rig.clock.sleep_for(2s);
  EXPECT_EQ(rig.dev.fifo_status()->entries, 32);
  auto d = rig.dev.drain_fifo();
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->size(), 32u);
  // Oldest kept: the first sample ≈ 11 ms after Measure.
  EXPECT_NEAR(d->front().raw[0], 256.0 * (to_seconds(start) + 0.0111), 2.0);
  EXPECT_NEAR(d->back().raw[0], d->front().raw[0] + 2.56 * 31, 2.0);
  EXPECT_EQ(rig.dev.counters().overflows, 1u);
}

TEST(Adxl345Fifo, EntriesWatermarkAndPopOnePerBurst) {
  adxl::Config c = zero_offset_config();
  c.fifo_mode = adxl::FifoMode::Stream;
  c.fifo_samples = 10;
  Adxl345Rig rig(c);
  ASSERT_TRUE(rig.dev.initialise().ok());
  const Nanos t0 = rig.clock.now();
  rig.clock.sleep_until(t0 + 11'100us + 8 * 10ms + 1ms);  // 9 samples
  EXPECT_EQ(read_reg(rig, Register::FIFO_STATUS), 9);
  EXPECT_EQ(rig.chip->fifo_entries(), 9u);
  EXPECT_EQ(read_reg(rig, Register::INT_SOURCE) & 0x02, 0);  // 9 < 10
  rig.clock.sleep_until(t0 + 11'100us + 9 * 10ms + 1ms);      // 10th sample
  EXPECT_EQ(read_reg(rig, Register::INT_SOURCE) & 0x82, 0x82);
  std::array<uint8_t, 6> b{};
  ASSERT_TRUE(rig.raw.read(A(Register::DATAX0), b).ok());  // pops one
  EXPECT_EQ(rig.chip->fifo_entries(), 9u);
  EXPECT_EQ(read_reg(rig, Register::INT_SOURCE) & 0x02, 0);  // below the watermark again
  std::array<uint8_t, 1> one{};
  ASSERT_TRUE(rig.raw.read(A(Register::DATAX0), one).ok());  // a single-byte read pops too (p. 21)
  EXPECT_EQ(rig.chip->fifo_entries(), 8u);
}

TEST(Adxl345Fifo, DrainBackdatesByOutputPeriod) {
  adxl::Config c = zero_offset_config();
  c.fifo_mode = adxl::FifoMode::Stream;
  c.fifo_samples = 16;
  Adxl345Rig rig(c);
  ASSERT_TRUE(rig.dev.initialise().ok());
  rig.clock.sleep_for(200ms);
  auto d = rig.dev.drain_fifo();
  ASSERT_TRUE(d.ok());
  // Measure began ~3 ms before initialise() returned (read-backs), the first
  // sample 11.1 ms after it, then one every 10 ms: 19 or 20 by now.
  ASSERT_GE(d->size(), 19u);
  ASSERT_LE(d->size(), 20u);
  for (size_t i = 1; i < d->size(); ++i) EXPECT_EQ((*d)[i].t - (*d)[i - 1].t, Nanos(10ms));
  EXPECT_LE(d->back().t, rig.clock.now());
  for (const auto& s : *d) {
    EXPECT_EQ(s.raw, (std::array<int16_t, 3>{0, 0, 256}));
    EXPECT_TRUE(s.flags & devices::kFromFifo);
  }
  EXPECT_EQ(d->back().counters.samples, d->size());
  EXPECT_EQ(rig.dev.counters().overflows, 0u);
  // Only what arrived during the 20 bursts (≈ 17 ms) is left.
  auto e = rig.dev.drain_fifo();
  ASSERT_TRUE(e.ok());
  EXPECT_LE(e->size(), 2u);
}

TEST(Adxl345Fifo, BypassClearsFifoStandbyPreservesIt) {
  adxl::Config c = zero_offset_config();
  c.fifo_mode = adxl::FifoMode::Stream;
  Adxl345Rig rig(c);
  ASSERT_TRUE(rig.dev.initialise().ok());
  rig.clock.sleep_for(100ms);
  const uint8_t entries = read_reg(rig, Register::FIFO_STATUS);
  EXPECT_GT(entries, 5);
  ASSERT_TRUE(rig.raw.write_u8(A(Register::POWER_CTL), 0x00).ok());  // standby (p. 14: FIFO preserved)
  rig.clock.sleep_for(100ms);
  EXPECT_EQ(read_reg(rig, Register::FIFO_STATUS), entries);
  ASSERT_TRUE(rig.raw.write_u8(A(Register::FIFO_CTL), 0x00).ok());  // bypass clears it (p. 21)
  EXPECT_EQ(read_reg(rig, Register::FIFO_STATUS), 0);
}

TEST(Adxl345Fifo, DrainInBypassIsUnsupported) {
  Adxl345Rig rig;
  ASSERT_TRUE(rig.dev.initialise().ok());
  auto d = rig.dev.drain_fifo();
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().kind, ErrorKind::Unsupported);
}

// ---- Power modes ----

TEST(Adxl345Power, StandbyProducesNoData) {
  Adxl345Rig rig;
  ASSERT_TRUE(rig.dev.initialise().ok());
  ASSERT_TRUE(rig.dev.read_when_ready(50ms).ok());
  ASSERT_TRUE(rig.raw.write_u8(A(Register::POWER_CTL), 0x00).ok());
  const uint64_t n = rig.chip->samples_converted();
  rig.clock.sleep_for(1s);
  EXPECT_FALSE(*rig.dev.data_ready());
  EXPECT_EQ(rig.chip->samples_converted(), n);
}

TEST(Adxl345Power, SleepSamplesAtWakeupRateWithDataReadySuppressed) {
  // p. 26 / Table 27: sleep mode samples at 8/4/2/1 Hz, suppresses
  // DATA_READY and the FIFO, but updates the output registers.
  const std::array<std::pair<adxl::Wakeup, int>, 4> cases{
      {{adxl::Wakeup::Hz8, 8}, {adxl::Wakeup::Hz4, 4}, {adxl::Wakeup::Hz2, 2}, {adxl::Wakeup::Hz1, 1}}};
  for (auto [w, hz] : cases) {
    adxl::Config c = zero_offset_config();
    c.sleep = true;
    c.wakeup = w;
    c.fifo_mode = adxl::FifoMode::Stream;
    Adxl345Rig rig(c);
    rig.set_g(0, 0, 0.5);
    ASSERT_TRUE(rig.dev.initialise().ok());
    const uint64_t n0 = rig.chip->samples_converted();
    // Poll INT_SOURCE every 50 ms for 10 s: DATA_READY never shows.
    bool ever_ready = false;
    for (int i = 0; i < 200; ++i) {
      rig.clock.sleep_for(50ms);
      ever_ready = ever_ready || (read_reg(rig, Register::INT_SOURCE) & 0x80) != 0;
    }
    EXPECT_FALSE(ever_ready);
    EXPECT_NEAR(static_cast<double>(rig.chip->samples_converted() - n0), 10.0 * hz, 1.0);
    EXPECT_EQ(read_reg(rig, Register::FIFO_STATUS), 0);
    std::array<uint8_t, 6> b{};
    ASSERT_TRUE(rig.raw.read(A(Register::DATAX0), b).ok());
    EXPECT_EQ(b[4] | (b[5] << 8), 128);  // 0.5 g at 256 LSB/g: registers are updated
    auto r = rig.dev.read_when_ready(500ms);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().kind, ErrorKind::Timeout);
  }
}

// ---- Self-test ----

TEST(Adxl345SelfTest, PassesAndRestoresConfiguration) {
  Adxl345Rig rig;  // thesis config: ±2 g 10-bit, 100 Hz, offsets -3 -3 -5
  ASSERT_TRUE(rig.dev.initialise().ok());
  auto r = rig.dev.self_test();
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(r->passed);
  EXPECT_TRUE(r->minimum_met);
  EXPECT_EQ(r->range, adxl::Range::G16);
  EXPECT_TRUE(r->full_resolution);
  EXPECT_EQ(r->samples_averaged, 10);
  // Emulator shift at 3.3 V: 0.65 g × 1.77 (X, Y), 1.0 g × 1.47 (Z), 256 LSB/g.
  EXPECT_NEAR(r->change_lsb[0], 0.65 * 1.77 * 256, 1.0);
  EXPECT_NEAR(r->change_lsb[1], -0.65 * 1.77 * 256, 1.0);
  EXPECT_NEAR(r->change_lsb[2], 1.0 * 1.47 * 256, 1.0);
  // Off: 1 g on Z plus the -5 offset at 256 LSB/g.
  EXPECT_NEAR(r->off_lsb[2], 256 - 20, 1.0);
  EXPECT_DOUBLE_EQ(r->limits[0].min, 50 * 1.77);  // Table 15 × Table 14 (3.3 V)
  EXPECT_DOUBLE_EQ(r->limits[2].max, 875 * 1.47);
  // Restored.
  EXPECT_EQ(rig.chip->peek(A(Register::DATA_FORMAT)), 0x00);
  EXPECT_EQ(rig.chip->peek(A(Register::BW_RATE)), 0x0A);
  EXPECT_EQ(rig.chip->peek(A(Register::POWER_CTL)), 0x08);
  EXPECT_EQ(rig.dev.config().range, adxl::Range::G2);
  auto s = rig.dev.read_when_ready(50ms);
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(rig.dev.read_when_ready(50ms).ok());
  s = rig.dev.read_when_ready(50ms);
  EXPECT_EQ(s->raw[2], 256 - 20);  // back in ±2 g 10-bit, no self-test force
}

TEST(Adxl345SelfTest, DeadSensorFails) {
  emulator::Adxl345EmulatorOptions o;
  o.self_test_shift_2v5_g = Vec3::Zero();
  Adxl345Rig rig({}, bus::kDefaultBusSpeed_hz, o);
  ASSERT_TRUE(rig.dev.initialise().ok());
  auto r = rig.dev.self_test();
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->passed);
  EXPECT_FALSE(r->minimum_met);
  EXPECT_EQ(r->within_limits, (std::array<bool, 3>{false, false, false}));
}

TEST(Adxl345SelfTest, ShiftAboveMaximumIsOutOfLimitsButMeetsMinimum) {
  emulator::Adxl345EmulatorOptions o;
  o.self_test_shift_2v5_g = Vec3(2.5, -0.65, 1.0);  // X above 2.10 g × 1.77
  Adxl345Rig rig({}, bus::kDefaultBusSpeed_hz, o);
  ASSERT_TRUE(rig.dev.initialise().ok());
  auto r = rig.dev.self_test();
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->within_limits[0]);
  EXPECT_TRUE(r->within_limits[1]);
  EXPECT_FALSE(r->passed);
  EXPECT_TRUE(r->minimum_met);  // p. 31: not necessarily a failure
}

TEST(Adxl345SelfTest, FaultMidwayStillRestoresConfiguration) {
  Adxl345Rig rig;
  ASSERT_TRUE(rig.dev.initialise().ok());
  rig.faults.add({.kind = bus::FaultRule::Kind::NackRegister, .address = kAddr, .reg = A(Register::DATAX0),
                  .skip = 8, .count = 1});
  auto r = rig.dev.self_test();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(*r.error().reg, A(Register::DATAX0));
  EXPECT_EQ(rig.chip->peek(A(Register::DATA_FORMAT)), 0x00);
  EXPECT_EQ(rig.chip->peek(A(Register::POWER_CTL)), 0x08);
}

// ---- Config re-check ----

TEST(Adxl345Driver, ConfigRecheckFindsResetAndReconfigures) {
  Adxl345Rig rig;
  ASSERT_TRUE(rig.dev.initialise().ok());
  for (int i = 0; i < 18; ++i) ASSERT_TRUE(rig.dev.check_next_config_register().ok());
  EXPECT_EQ(rig.dev.counters().config_checks, 18u);
  EXPECT_EQ(rig.dev.counters().config_mismatches, 0u);
  ASSERT_TRUE(rig.bus.reset_device(kAddr));  // brown-out: registers back to Table 19
  for (int i = 0; i < 9; ++i) ASSERT_TRUE(rig.dev.check_next_config_register().ok());
  EXPECT_EQ(rig.dev.counters().config_mismatches, 1u);
  EXPECT_EQ(rig.dev.counters().reconfigurations, 1u);
  EXPECT_EQ(rig.chip->peek(A(Register::POWER_CTL)), 0x08);
  EXPECT_EQ(rig.chip->peek(A(Register::OFSZ)), 0xFB);
  EXPECT_TRUE(rig.dev.read_when_ready(50ms).ok());
}

// --accel-offsets X,Y,Z (adxl345::parse_offsets): OFSX..OFSZ are 8-bit two's
// complement, 15.6 mg/LSB (datasheet, registers 0x1E-0x20): -128..127 whole.
TEST(Adxl345Offsets, ThreeWholeNumbersInTheRegistersRange) {
  const auto thesis = adxl::parse_offsets("-3,-3,-5");
  ASSERT_TRUE(thesis.ok()) << thesis.error().to_string();
  EXPECT_EQ(*thesis, (std::array<int8_t, 3>{-3, -3, -5}));
  const auto edges = adxl::parse_offsets("-128, 127 ,+0");
  ASSERT_TRUE(edges.ok()) << edges.error().to_string();
  EXPECT_EQ(*edges, (std::array<int8_t, 3>{-128, 127, 0}));
  for (const std::string t : {"1,2,300", "-129,0,0", "0,128,0", "1.5,0,0", "1e1,0,0", "1,2", "1,2,3,4", "", "a,b,c",
                              "1,,3", "0x10,0,0", "99999999999999999999,0,0"}) {
    const auto r = adxl::parse_offsets(t);
    ASSERT_FALSE(r.ok()) << t;
    EXPECT_EQ(r.error().kind, ErrorKind::InvalidArgument);
    EXPECT_EQ(r.error().message,
              "--accel-offsets '" + t + "' must be X,Y,Z with each a whole number in -128..127 LSB (15.6 mg)");
  }
}
