#include "bus/fault_bus.hpp"

#include <cerrno>
#include <cstdio>
#include <iterator>

namespace imulab::bus {
namespace {

bool matches(const FaultRule& rule, std::span<const I2cMessage> messages) {
  for (const auto& m : messages) {
    if (m.address != rule.address) continue;
    if (!rule.reg) return true;
    // The register pointer is the first byte of the first write to the device.
    if (m.direction == Direction::Write && !m.data.empty()) return m.data[0] == *rule.reg;
  }
  return false;
}

}  // namespace

FaultBus::FaultBus(I2cBus& inner, std::function<bool(uint16_t)> reset_device)
    : inner_(inner), reset_device_(std::move(reset_device)) {}

size_t FaultBus::add(FaultRule rule, bool armed) {
  rules_.push_back({rule});
  rules_.back().armed = armed;
  if (armed) live_.push_back(rules_.size() - 1);
  return rules_.size() - 1;
}
void FaultBus::arm(size_t id) {
  if (id >= rules_.size() || rules_[id].armed) return;
  rules_[id].armed = true;
  live_.push_back(id);
}
void FaultBus::remove(size_t id) {
  if (id < rules_.size()) rules_[id].armed = false;
}
void FaultBus::clear() {
  rules_.clear();
  live_.clear();
}

// Calls f(byte, index) for every byte read from `address`, in order.
template <class F>
void for_each_read_byte(std::span<I2cMessage> messages, uint16_t address, F&& f) {
  size_t index = 0;
  for (auto& m : messages) {
    if (m.direction != Direction::Read || m.address != address) continue;
    for (auto& b : m.data) f(b, index++);
  }
}

Status FaultBus::transfer(std::span<I2cMessage> messages) {
  // Rules that change what is read, applied after the transfer.
  Armed* on_read[4] = {};
  size_t n_on_read = 0;
  // Forget the rules that can no longer fire (removed, count used up), in
  // order: a soak adds a one-transfer rule per fault, hours of them, and
  // every transfer would walk them all.
  size_t w = 0;
  for (size_t id : live_) {
    const Armed& a = rules_[id];
    if (a.armed && a.fired < a.rule.count) live_[w++] = id;
  }
  live_.resize(w);
  for (size_t id : live_) {
    Armed& a = rules_[id];
    if (!matches(a.rule, messages)) continue;
    if (a.seen++ < a.rule.skip || a.fired >= a.rule.count) continue;
    ++a.fired;
    ++injected_;
    char where[48];
    std::snprintf(where, sizeof where, "injected fault at 0x%02X", a.rule.address);
    switch (a.rule.kind) {
      case FaultRule::Kind::NackAddress:
      case FaultRule::Kind::NackRegister:
        return make_error(ErrorKind::Nack, std::string(where) + ": no ACK", EREMOTEIO);
      case FaultRule::Kind::Timeout:
        return make_error(ErrorKind::Timeout, std::string(where) + ": bus timeout", ETIMEDOUT);
      case FaultRule::Kind::ResetDevice:
        if (reset_device_) reset_device_(a.rule.address);
        break;
      case FaultRule::Kind::CorruptByte:
      case FaultRule::Kind::StuckData:
      case FaultRule::Kind::ClearBits:
        if (n_on_read < std::size(on_read)) on_read[n_on_read++] = &a;
        break;
    }
  }
  Status st = inner_.transfer(messages);
  if (!st) return st;
  for (size_t i = 0; i < n_on_read; ++i) {
    Armed& a = *on_read[i];
    const FaultRule& r = a.rule;
    switch (r.kind) {
      case FaultRule::Kind::CorruptByte:
        for_each_read_byte(messages, r.address, [&](uint8_t& b, size_t k) {
          if (k == r.byte_index) b ^= r.xor_mask;
        });
        break;
      case FaultRule::Kind::ClearBits:
        for_each_read_byte(messages, r.address, [&](uint8_t& b, size_t k) {
          if (k == r.byte_index) b &= static_cast<uint8_t>(~r.xor_mask);
        });
        break;
      case FaultRule::Kind::StuckData:
        // Read bytes from `byte_index` on are frozen: the first time a byte
        // position is read while the rule is armed it is recorded, later
        // reads hand that back (a chip whose output registers stopped
        // updating). Bytes before `byte_index` (a status byte in the same
        // burst) stay live.
        for_each_read_byte(messages, r.address, [&](uint8_t& b, size_t k) {
          if (k < r.byte_index) return;
          const size_t i = k - r.byte_index;
          if (i < a.frozen.size()) {
            b = a.frozen[i];
          } else if (i == a.frozen.size()) {
            a.frozen.push_back(b);
          }
        });
        break;
      default: break;
    }
  }
  return st;
}

}  // namespace imulab::bus
