// Fault injection between a driver and any bus: refuse an address or one
// register (NACK), time out, corrupt a byte read, or power-cycle a device
// mid-run, freeze a register's bytes (stuck data) or hold status bits at 0
// (a data-ready bit that is never set). Used by the conformance suite to prove that every failure
// surfaces as an error naming the chip and register, and by soak tests.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "bus/i2c_bus.hpp"

namespace imulab::bus {

struct FaultRule {
  enum class Kind {
    NackAddress,   // the device does not acknowledge its address (EREMOTEIO)
    NackRegister,  // transfers that address `reg` fail with a NACK (EREMOTEIO)
    Timeout,       // the transfer times out (ETIMEDOUT), nothing is read
    CorruptByte,   // the transfer succeeds but read byte `byte_index` is XORed with `xor_mask`
    ResetDevice,   // the device is power-cycled just before the transfer
    StuckData,     // the transfer succeeds but read bytes from `byte_index` on are those first read under the rule
    ClearBits,     // the transfer succeeds but read byte `byte_index` has the bits of `xor_mask` cleared
  };
  Kind kind = Kind::NackAddress;
  uint16_t address = 0;
  // Register filter: the first byte of the transfer's first write message
  // to `address` (the register pointer). Empty = any transfer to address.
  std::optional<uint8_t> reg;
  uint64_t skip = 0;  // let this many matching transfers through first
  uint64_t count = std::numeric_limits<uint64_t>::max();  // then fire this many times
  size_t byte_index = 0;
  uint8_t xor_mask = 0xFF;  // CorruptByte: XORed in; ClearBits: cleared
};

class FaultBus final : public I2cBus {
 public:
  // `reset_device` power-cycles the device at an address (EmulatedBus::reset_device).
  explicit FaultBus(I2cBus& inner, std::function<bool(uint16_t)> reset_device = {});
  // Returns the rule's id (for fired(), arm() and remove()). A rule added
  // disarmed waits for arm(): a schedule can be laid out (and its memory
  // taken) before the run.
  size_t add(FaultRule rule, bool armed = true);
  void arm(size_t id);
  // Disarms one rule (a time-limited fault ends); its fired() count stays.
  void remove(size_t id);
  void clear();
  uint64_t fired(size_t id) const { return id < rules_.size() ? rules_[id].fired : 0; }
  uint64_t injected() const { return injected_; }  // faults fired so far

  Status transfer(std::span<I2cMessage> messages) override;
  std::string name() const override { return "fault(" + inner_.name() + ")"; }

 private:
  struct Armed {
    FaultRule rule;
    uint64_t seen = 0;
    uint64_t fired = 0;
    bool armed = true;
    std::vector<uint8_t> frozen;  // StuckData: the read bytes at the first firing
  };
  I2cBus& inner_;
  std::function<bool(uint16_t)> reset_device_;
  std::vector<Armed> rules_;
  std::vector<size_t> live_;  // ids of the rules that may still fire, in the order added
  uint64_t injected_ = 0;
};

}  // namespace imulab::bus
