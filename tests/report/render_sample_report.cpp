// Writes the sample report (sample_document.hpp) for the browser test:
//   render_sample_report OUT_DIR [--broken]
// OUT_DIR/report.html, OUT_DIR/results.json and a CSV per table.
#include <cstdio>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

#include "sample_document.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3 || (argc == 3 && std::strcmp(argv[2], "--broken") != 0)) {
    std::fprintf(stderr, "usage: render_sample_report OUT_DIR [--broken]\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::fprintf(stderr, "render_sample_report: cannot create %s: %s\n", dir.c_str(), ec.message().c_str());
    return 1;
  }
  const auto doc = imulab::report::sample::sample_document({.broken = argc == 3});
  for (const auto& [name, text] : {std::pair{"report.html", imulab::report::render_html(doc)},
                                   std::pair{"results.json", imulab::report::to_json(doc).dump(2) + "\n"}}) {
    std::ofstream out(dir / name, std::ios::binary);
    out << text;
    if (!out.flush()) {
      std::fprintf(stderr, "render_sample_report: cannot write %s\n", (dir / name).c_str());
      return 1;
    }
  }
  if (auto s = imulab::report::write_table_csvs(doc, dir); !s.ok()) {
    std::fprintf(stderr, "render_sample_report: %s\n", s.error().to_string().c_str());
    return 1;
  }
  std::printf("%s\n", (dir / "report.html").c_str());
  return 0;
}
