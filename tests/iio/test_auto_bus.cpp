// --bus auto against known truth: the emulated stick stands in for one
// /dev/i2c-N among adapters that are missing, refused or empty.
#include <gtest/gtest.h>

#include <cerrno>

#include "bus/emulated_bus.hpp"
#include "iio/auto_bus.hpp"
#include "sim/stick.hpp"

using namespace imulab;

namespace {

// Hands the emulated stick's bus out as an owned I2cBus.
class Forward final : public bus::I2cBus {
 public:
  explicit Forward(bus::I2cBus& inner) : inner_(inner) {}
  Status transfer(std::span<bus::I2cMessage> m) override { return inner_.transfer(m); }
  std::string name() const override { return "forward(" + inner_.name() + ")"; }

 private:
  bus::I2cBus& inner_;
};

Error os_error(const std::string& name, int err) {
  Error e = make_error(ErrorKind::Io, "cannot open", err);
  e.device = name;
  return e;
}

struct AutoBusTest : ::testing::Test {
  VirtualClock clock;
  sim::StickConfig config;
  std::unique_ptr<sim::EmulatedStick> stick;
  bus::EmulatedBus empty{clock};  // an adapter with nothing on it
  std::string stick_on = "/dev/i2c-3";
  iio::AdapterOpener opener() {
    return [this](const std::string& name) -> Result<std::unique_ptr<bus::I2cBus>> {
      if (name == "/dev/i2c-0") return os_error(name, EACCES);
      if (name == "/dev/i2c-1") return std::unique_ptr<bus::I2cBus>(std::make_unique<Forward>(empty));
      if (name == stick_on && stick) return std::unique_ptr<bus::I2cBus>(std::make_unique<Forward>(stick->bus()));
      return os_error(name, ENOENT);
    };
  }
};

}  // namespace

TEST_F(AutoBusTest, FindsTheStickOnWhicheverAdapterItIs) {
  stick = std::make_unique<sim::EmulatedStick>(config, clock);
  auto found = iio::find_stick_bus(iio::default_adapters(8), opener());
  ASSERT_TRUE(found.ok()) << found.error().to_string();
  EXPECT_TRUE(found->probe.usable());
  EXPECT_EQ(found->bus->name(), "forward(sim)");
  // Tried: the refused one, the empty one, the stick; missing ones are silent
  // and the search stops at the whole stick.
  ASSERT_EQ(found->tried.size(), 3u);
  EXPECT_NE(found->tried[0].find("/dev/i2c-0"), std::string::npos);
  EXPECT_NE(found->tried[1].find("0 of the stick's 3"), std::string::npos);
  EXPECT_NE(found->tried[2].find("/dev/i2c-3: 3 of the stick's 3"), std::string::npos);
}

TEST_F(AutoBusTest, PrefersTheAdapterWithMoreOfTheChips) {
  // A stick without its gyroscope on i2c-3, the whole stick on i2c-5.
  config.gyro_present = false;
  stick = std::make_unique<sim::EmulatedStick>(config, clock);
  sim::StickConfig whole;
  VirtualClock clock2;
  sim::EmulatedStick other(whole, clock2);
  auto base = opener();
  auto open = [&](const std::string& name) -> Result<std::unique_ptr<bus::I2cBus>> {
    if (name == "/dev/i2c-5") return std::unique_ptr<bus::I2cBus>(std::make_unique<Forward>(other.bus()));
    return base(name);
  };
  auto found = iio::find_stick_bus(iio::default_adapters(8), open);
  ASSERT_TRUE(found.ok());
  EXPECT_TRUE(found->probe.usable());
  EXPECT_NE(found->tried.back().find("/dev/i2c-5: 3"), std::string::npos);
}

TEST_F(AutoBusTest, NoChipsSaysWhereItLookedAndAsksAboutPermissions) {
  auto found = iio::find_stick_bus(iio::default_adapters(4), opener());
  ASSERT_FALSE(found.ok());
  const std::string m = found.error().to_string();
  EXPECT_NE(m.find("no chips found on /dev/i2c-0../dev/i2c-3"), std::string::npos) << m;
  EXPECT_NE(m.find("permissions?"), std::string::npos) << m;
  EXPECT_NE(m.find("/dev/i2c-1: 0 of the stick's 3"), std::string::npos) << m;
  // Nothing at all present.
  auto none = iio::find_stick_bus({"/dev/i2c-7"}, opener());
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("0 adapters present"), std::string::npos) << none.error().message;
}
