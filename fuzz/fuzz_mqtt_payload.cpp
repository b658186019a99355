// MQTT messages a subscriber decodes (src/mqtt/payload.cpp, PAYLOAD.md):
// samples, orientation and health, each in JSON or binary. The first byte
// picks the decoder (0: sample, 1: orientation, 2: health, by its value
// mod 3); the rest is the payload as it came off the broker.
#include <cstdlib>
#include <span>

#include "fuzz_common.hpp"
#include "mqtt/payload.hpp"

namespace {

using namespace imulab;

// What a decoded message promises: written again in either form, it
// decodes again, and its binary form is a fixed point (decode, encode,
// decode, encode gives the same bytes).
template <typename Message, typename Decode>
void check_round_trip(const Message& m, Decode decode) {
  const std::vector<uint8_t> binary = mqtt::encode_binary(m);
  auto again = decode(std::span<const uint8_t>(binary));
  if (!again) std::abort();
  if (mqtt::encode_binary(*again) != binary) std::abort();
  const std::string json = mqtt::encode_json(m);
  if (!decode(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(json.data()), json.size()))) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::span<const uint8_t> payload(data + 1, size - 1);
  switch (data[0] % 3) {
    case 0: {
      auto r = mqtt::decode_sample(payload);
      fuzz::check_result(r);
      if (r) check_round_trip(*r, mqtt::decode_sample);
      break;
    }
    case 1: {
      auto r = mqtt::decode_orientation(payload);
      fuzz::check_result(r);
      if (r) check_round_trip(*r, mqtt::decode_orientation);
      break;
    }
    default: {
      auto r = mqtt::decode_health(payload);
      fuzz::check_result(r);
      if (r) check_round_trip(*r, mqtt::decode_health);
      break;
    }
  }
  return 0;
}
