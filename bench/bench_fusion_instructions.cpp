// Instructions per filter update, counted by callgrind (machine-independent,
// unlike time):
//   valgrind --tool=callgrind build/bench/bench_fusion_instructions madgwick 100000
// Under callgrind the program zeroes the counters after start-up and a
// warm-up, runs the updates, dumps the counters of that loop alone to
// callgrind.out.<pid>.1 and prints instructions per update from it. Without
// valgrind it just runs (a profiling target). The loop adds a few tens of
// instructions per update of its own (ring index, the virtual call, the
// returned Estimate).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

#include "fusion/registry.hpp"
#include "fusion_inputs.hpp"

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define IMULAB_HAVE_CALLGRIND 1
#endif

using namespace imulab;

namespace {

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s FILTER [UPDATES] [--6d] [--params FILE]\n"
               "  Runs UPDATES (default 100000) updates of FILTER at 100 Hz (9D; --6d without the\n"
               "  magnetometer), with its defaults or FILE's table for it (the TOML of --params,\n"
               "  e.g. src/eval/vqf_broad.toml). For instructions per update run it under callgrind:\n"
               "    valgrind --tool=callgrind %s madgwick 100000\n"
               "  filters:",
               argv0, argv0);
  for (const std::string& n : fusion::filter_names()) std::fprintf(stderr, " %s", n.c_str());
  std::fprintf(stderr, "\n");
  return 2;
}

// The "summary:" (or "totals:") line of a callgrind dump: instructions.
double callgrind_total(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    for (const char* key : {"summary: ", "totals: "})
      if (line.rfind(key, 0) == 0) return std::strtod(line.c_str() + std::char_traits<char>::length(key), nullptr);
  }
  return -1.0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage(argv[0]);
  const std::string name = argv[1];
  long updates = 100000;
  bool with_mag = true;
  fusion::ParamMap params;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--6d") {
      with_mag = false;
    } else if (arg == "--params" && i + 1 < argc) {
      auto tables = fusion::load_filter_params(argv[++i]);
      if (!tables) {
        std::fprintf(stderr, "bench_fusion_instructions: %s\n", tables.error().to_string().c_str());
        return 2;
      }
      const auto table = tables->find(name);
      if (table == tables->end()) {
        std::fprintf(stderr, "bench_fusion_instructions: %s has no [%s] table\n", argv[i], name.c_str());
        return 2;
      }
      params = table->second;
    } else {
      char* end = nullptr;
      updates = std::strtol(argv[i], &end, 10);
      if (*end != '\0' || updates <= 0) return usage(argv[0]);
    }
  }
  auto filter = fusion::make_filter(name, bench::kFusionSamplePeriod_s, params);
  if (!filter) {
    std::fprintf(stderr, "bench_fusion_instructions: %s\n", filter.error().to_string().c_str());
    return 2;
  }
  const std::vector<fusion::ImuSample> inputs = bench::fusion_inputs(with_mag);
  double sink = 0.0;
  for (size_t i = 0; i < inputs.size(); ++i) sink += (*filter)->update(inputs[i]).earth_from_sensor.w();  // warm-up

#ifdef IMULAB_HAVE_CALLGRIND
  CALLGRIND_ZERO_STATS;
#endif
  for (long i = 0; i < updates; ++i)
    sink += (*filter)->update(inputs[static_cast<size_t>(i) & (inputs.size() - 1)]).earth_from_sensor.w();
#ifdef IMULAB_HAVE_CALLGRIND
  CALLGRIND_DUMP_STATS_AT("updates");
  if (RUNNING_ON_VALGRIND) {
    const std::string dump = "callgrind.out." + std::to_string(getpid()) + ".1";
    const double total = callgrind_total(dump);
    if (total > 0)
      std::printf("%s %s: %.0f instructions per update (%ld updates, %s)\n", name.c_str(), with_mag ? "9D" : "6D",
                  total / static_cast<double>(updates), updates, dump.c_str());
    else
      std::printf("%s: callgrind's dump %s not found (--callgrind-out-file?): divide its total by %ld\n",
                  name.c_str(), dump.c_str(), updates);
  }
#endif
  std::printf("%s %s: %ld updates done (checksum %.6f)\n", name.c_str(), with_mag ? "9D" : "6D", updates, sink);
  return 0;
}
