#include "web/assets.hpp"

#include <cstddef>
#include <vector>

namespace imulab::web {
namespace detail {
extern const EmbeddedFile kFiles[];
extern const std::size_t kFileCount;
}  // namespace detail

namespace {

std::string_view content_type_of(std::string_view name) {
  const auto ends = [&](std::string_view ext) {
    return name.size() >= ext.size() && name.substr(name.size() - ext.size()) == ext;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".svg")) return "image/svg+xml";
  if (ends(".png")) return "image/png";
  if (ends(".json")) return "application/json";
  return "application/octet-stream";
}

}  // namespace

std::span<const Asset> assets() {
  static const std::vector<Asset> all = [] {
    std::vector<Asset> v;
    for (std::size_t i = 0; i < detail::kFileCount; ++i)
      v.push_back({detail::kFiles[i].name, content_type_of(detail::kFiles[i].name), detail::kFiles[i].bytes});
    return v;
  }();
  return all;
}

std::optional<Asset> find_asset(std::string_view name) {
  for (const Asset& a : assets())
    if (a.name == name) return a;
  return std::nullopt;
}

}  // namespace imulab::web
