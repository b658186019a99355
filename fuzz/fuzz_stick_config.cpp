// The emulator's configuration (src/sim/stick_config.cpp): `study --config`,
// `--sim-config`, `imulab emulate`'s scenario and a recording's header
// scenario. An accepted config must round-trip through to_toml, as
// stick.hpp promises (replay rebuilds the emulator from that text).
#include "fuzz_common.hpp"
#include "sim/stick.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  auto r = sim::parse_stick_config(fuzz::text(data, size), "fuzz.toml");
  fuzz::check_result(r);
  if (!r) return 0;
  auto again = sim::parse_stick_config(sim::to_toml(*r), "fuzz.toml (written back)");
  if (!again) {
    std::fprintf(stderr, "fuzz: written-back config rejected: %s\n", again.error().to_string().c_str());
    std::abort();
  }
  (void)sim::resolve_error_models(r->errors);
  return 0;
}
