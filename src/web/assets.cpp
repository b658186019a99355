#include "web/assets.hpp"

#include <cstddef>

namespace imulab::web {
namespace detail {
extern const Asset kAssets[];
extern const std::size_t kAssetCount;
}  // namespace detail

std::span<const Asset> assets() { return {detail::kAssets, detail::kAssetCount}; }

std::optional<Asset> find_asset(std::string_view name) {
  for (const Asset& a : assets())
    if (a.name == name) return a;
  return std::nullopt;
}

}  // namespace imulab::web
