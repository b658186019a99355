// Filter parameter files (src/fusion/registry.cpp): `--fusion-params FILE`
// and `eval broad --params`. Accepted parameters build their filter or
// give a clear error.
#include "fusion/registry.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  auto r = fusion::parse_filter_params(fuzz::text(data, size), "fuzz.toml");
  fuzz::check_result(r);
  if (!r) return 0;
  for (const auto& [name, params] : *r) {
    auto f = fusion::make_filter(name, 0.01, params);  // 100 Hz: any valid period
    // The file's checks are ranges; a filter may refuse more when it is built (vqf's correction_divider
    // must be whole: 1.2 passes the file and fails here, found by this harness). Still a clear error.
    fuzz::check_result(f);
  }
  return 0;
}
