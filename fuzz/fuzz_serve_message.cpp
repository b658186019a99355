// WebSocket control messages from a browser (src/serve/protocol.cpp,
// PROTOCOL.md): any text a client sends.
#include <string_view>

#include "fuzz_common.hpp"
#include "serve/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  auto r = serve::parse_client_message(std::string_view(reinterpret_cast<const char*>(data), size));
  fuzz::check_result(r);
  if (r && !std::isfinite(r->value)) std::abort();  // PROTOCOL.md: numbers are finite
  return 0;
}
