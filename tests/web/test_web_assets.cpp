#include "web/assets.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace {

using imulab::web::assets;
using imulab::web::find_asset;

TEST(WebAssets, EveryBundleAndStyleSheetIsEmbeddedWithItsType) {
  for (std::string_view name : {"report.js", "serve.js", "view_worker.js", "uPlot.min.css"}) {
    auto a = find_asset(name);
    ASSERT_TRUE(a) << name;
    EXPECT_GT(a->bytes.size(), 1000u) << name;
  }
  EXPECT_EQ(find_asset("report.js")->content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(find_asset("view_worker.js")->content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(find_asset("uPlot.min.css")->content_type, "text/css; charset=utf-8");
}

TEST(WebAssets, TheEmbeddedBytesAreTheFileExactly) {
  // The style sheet comes straight from the npm package: compare byte for byte.
  std::ifstream in(std::string(IMULAB_SOURCE_DIR) + "/web/node_modules/uplot/dist/uPlot.min.css", std::ios::binary);
  ASSERT_TRUE(in);
  std::stringstream file;
  file << in.rdbuf();
  EXPECT_EQ(find_asset("uPlot.min.css")->bytes, file.str());
}

TEST(WebAssets, NamesAreUniqueAndNothingElseCanBeNamed) {
  std::set<std::string_view> names;
  for (const auto& a : assets()) EXPECT_TRUE(names.insert(a.name).second) << a.name;
  for (std::string_view bad : {"", "/report.js", "../report.js", "report.js/", "REPORT.JS", "dist/report.js",
                               "../../etc/passwd", "report.js%00"})
    EXPECT_FALSE(find_asset(bad)) << bad;
}

}  // namespace
