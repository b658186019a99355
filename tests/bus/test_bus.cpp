#include <gtest/gtest.h>

#include <cerrno>

#include "bus/emulated_bus.hpp"
#include "bus/fault_bus.hpp"
#include "bus/register_io.hpp"
#include "bus/trace_bus.hpp"
#include "emulator/register_chip.hpp"

using namespace imulab;
using namespace imulab::bus;

namespace {

// A four-register toy chip: 0x00 ID (RO), 0x01 RW, 0x02 RW with mask 0x0F, 0x03 WO.
constexpr emulator::RegisterSpec kToyTable[] = {
    {0x00, "ID", 0xA5, emulator::Access::ReadOnly},
    {0x01, "CTRL", 0x10, emulator::Access::ReadWrite},
    {0x02, "MASKED", 0x00, emulator::Access::ReadWrite, 0x0F},
    {0x03, "CMD", 0x00, emulator::Access::WriteOnly},
};

class ToyChip : public emulator::RegisterChip {
 public:
  ToyChip() : RegisterChip("TOY", kToyTable) {}
  int advances = 0;

 protected:
  void advance_to(Nanos) override { ++advances; }
};

struct Fixture : ::testing::Test {
  VirtualClock clock;
  EmulatedBus bus{clock};
  std::shared_ptr<ToyChip> chip = std::make_shared<ToyChip>();
  void SetUp() override { bus.attach(0x40, chip); }
};

}  // namespace

TEST_F(Fixture, AbsentAddressNacksWithEremoteio) {
  RegisterIo io(bus, 0x41, "NOBODY@0x41");
  auto r = io.read_u8(0x00);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::Nack);
  EXPECT_EQ(r.error().errno_value, EREMOTEIO);
  EXPECT_EQ(r.error().device, "NOBODY@0x41");
  ASSERT_TRUE(r.error().reg.has_value());
  EXPECT_EQ(*r.error().reg, 0x00);
}

TEST_F(Fixture, RegisterTableResetReadOnlyMaskAndAutoIncrement) {
  RegisterIo io(bus, 0x40, "TOY@0x40");
  std::array<uint8_t, 4> all{};
  ASSERT_TRUE(io.read(0x00, all).ok());
  EXPECT_EQ(all, (std::array<uint8_t, 4>{0xA5, 0x10, 0x00, 0x00}));
  ASSERT_TRUE(io.write_u8(0x00, 0x11).ok());  // read-only: ignored
  ASSERT_TRUE(io.write_u8(0x02, 0xFF).ok());  // masked to the low nibble
  ASSERT_TRUE(io.write_u8(0x03, 0x77).ok());  // write-only: reads 0
  ASSERT_TRUE(io.read(0x00, all).ok());
  EXPECT_EQ(all, (std::array<uint8_t, 4>{0xA5, 0x10, 0x0F, 0x00}));
  EXPECT_EQ(chip->peek(0x03), 0x77);
  chip->power_on_reset();
  EXPECT_EQ(chip->peek(0x02), 0x00);
}

TEST_F(Fixture, EveryTransferSpendsItsWireTime) {
  RegisterIo io(bus, 0x40, "TOY@0x40");
  std::array<uint8_t, 6> six{};
  ASSERT_TRUE(io.read(0x00, six).ok());
  // START + (addr + 1 byte) + START + (addr + 6 bytes) + STOP = 1+18+1+63+1 = 84 clocks at 100 kHz.
  EXPECT_EQ(clock.now().count(), 840'000);
  EXPECT_EQ(chip->advances, 1);
}

TEST_F(Fixture, FaultBusNacksOneRegisterOnlyAndCounts) {
  FaultBus faults(bus);
  faults.add({.kind = FaultRule::Kind::NackRegister, .address = 0x40, .reg = 0x01, .skip = 1, .count = 1});
  RegisterIo io(faults, 0x40, "TOY@0x40");
  EXPECT_TRUE(io.read_u8(0x00).ok());
  EXPECT_TRUE(io.read_u8(0x01).ok());   // skipped once
  auto r = io.read_u8(0x01);             // fires
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::Nack);
  EXPECT_EQ(*r.error().reg, 0x01);
  EXPECT_TRUE(io.read_u8(0x01).ok());   // count exhausted
  EXPECT_EQ(faults.injected(), 1u);
}

TEST_F(Fixture, FaultBusTimeoutCorruptionAndReset) {
  FaultBus faults(bus, [this](uint16_t a) { return bus.reset_device(a); });
  RegisterIo io(faults, 0x40, "TOY@0x40");
  faults.add({.kind = FaultRule::Kind::Timeout, .address = 0x40, .count = 1});
  auto t = io.read_u8(0x00);
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.error().kind, ErrorKind::Timeout);
  EXPECT_EQ(t.error().errno_value, ETIMEDOUT);

  faults.clear();
  faults.add({.kind = FaultRule::Kind::CorruptByte, .address = 0x40, .count = 1, .byte_index = 0, .xor_mask = 0x01});
  EXPECT_EQ(*io.read_u8(0x00), 0xA4);
  EXPECT_EQ(*io.read_u8(0x00), 0xA5);

  faults.clear();
  ASSERT_TRUE(io.write_u8(0x01, 0x55).ok());
  faults.add({.kind = FaultRule::Kind::ResetDevice, .address = 0x40, .count = 1});
  EXPECT_EQ(*io.read_u8(0x01), 0x10);  // back to its reset value
}

TEST_F(Fixture, FaultBusStuckDataAndClearedBitsUntilRemoved) {
  FaultBus faults(bus);
  RegisterIo io(faults, 0x40, "TOY@0x40");
  ASSERT_TRUE(io.write_u8(0x01, 0x11).ok());
  const size_t stuck = faults.add({.kind = FaultRule::Kind::StuckData, .address = 0x40, .reg = 0x01});
  EXPECT_EQ(*io.read_u8(0x01), 0x11);  // first firing: what the register holds, frozen
  ASSERT_TRUE(io.write_u8(0x01, 0x22).ok());  // (a write is a matching transfer too: it fires, reads nothing)
  EXPECT_EQ(*io.read_u8(0x01), 0x11);
  EXPECT_EQ(chip->peek(0x01), 0x22);  // the chip has the new value; the bus hands back the old
  faults.remove(stuck);
  EXPECT_EQ(*io.read_u8(0x01), 0x22);
  EXPECT_EQ(faults.fired(stuck), 3u);

  const size_t masked = faults.add({.kind = FaultRule::Kind::ClearBits, .address = 0x40, .reg = 0x00, .xor_mask = 0x05});
  EXPECT_EQ(*io.read_u8(0x00), 0xA0);  // 0xA5 with bits 0 and 2 held at 0
  EXPECT_EQ(*io.read_u8(0x00), 0xA0);
  EXPECT_EQ(*io.read_u8(0x01), 0x22);  // another register is untouched
  faults.remove(masked);
  EXPECT_EQ(*io.read_u8(0x00), 0xA5);
  EXPECT_EQ(faults.fired(masked), 2u);
  EXPECT_EQ(faults.injected(), 5u);

  // Laid out disarmed, fired only once armed.
  const size_t later = faults.add({.kind = FaultRule::Kind::NackAddress, .address = 0x40, .count = 1}, false);
  EXPECT_TRUE(io.read_u8(0x00).ok());
  faults.arm(later);
  EXPECT_FALSE(io.read_u8(0x00).ok());
  EXPECT_TRUE(io.read_u8(0x00).ok());  // count used up
  EXPECT_EQ(faults.fired(later), 1u);
}

TEST_F(Fixture, TraceRecordsBytesAndOutcome) {
  std::vector<TraceEntry> log;
  TraceBus trace(bus, clock, [&](const TraceEntry& e) { log.push_back(e); });
  RegisterIo io(trace, 0x40, "TOY@0x40");
  std::array<uint8_t, 2> two{};
  ASSERT_TRUE(io.read(0x00, two).ok());
  RegisterIo absent(trace, 0x41, "X");
  EXPECT_FALSE(absent.read_u8(0).ok());
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(format_trace(log[0]), "0x40 W 00 | 0x40 R 2: a5 10 -> ok");
  EXPECT_FALSE(log[1].ok);
  EXPECT_NE(log[1].error.find("0x41"), std::string::npos);
}
