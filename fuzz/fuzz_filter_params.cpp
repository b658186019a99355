// Filter parameter files (src/fusion/registry.cpp): `--fusion-params FILE`
// and `eval broad --params`. Accepted parameters must build their filter.
#include "fusion/registry.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  auto r = fusion::parse_filter_params(fuzz::text(data, size), "fuzz.toml");
  fuzz::check_result(r);
  if (!r) return 0;
  for (const auto& [name, params] : *r) {
    auto f = fusion::make_filter(name, 0.01, params);  // 100 Hz: any valid period
    if (!f) {
      std::fprintf(stderr, "fuzz: accepted parameters do not build %s: %s\n", name.c_str(), f.error().to_string().c_str());
      std::abort();
    }
  }
  return 0;
}
