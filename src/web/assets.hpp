#pragma once
// The front-end files built from web/ (bundled JS, CSS, static pages),
// embedded in the program so the study report and `imulab serve` work with
// no network and no files beside the binary.
#include <optional>
#include <span>
#include <string_view>

namespace imulab::web {

struct Asset {
  std::string_view name;          // as served: "report.js", "index.html"
  std::string_view content_type;  // HTTP Content-Type, from the name's extension
  std::string_view bytes;
};

namespace detail {
struct EmbeddedFile {  // what web/CMakeLists.txt generates
  std::string_view name;
  std::string_view bytes;
};
}  // namespace detail

// Every embedded asset, in build order.
std::span<const Asset> assets();
// The asset of that exact name; nothing for any other name (so a server
// that serves only these can never be led outside them).
std::optional<Asset> find_asset(std::string_view name);

}  // namespace imulab::web
