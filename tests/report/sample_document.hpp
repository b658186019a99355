#pragma once
// A report document with every kind of block and figure the renderer draws:
// line, points, line+points, log–log Allan deviation with its confidence
// band, an equal-aspect magnetometer ellipse and its corrected circle (x not
// monotone: uPlot's mode 2), series on different x in one figure, missing
// values, and text that would break out of the HTML if not escaped. Seeded:
// the same document every run.
#include "report/document.hpp"

namespace imulab::report::sample {

struct SampleOptions {
  // Adds the figure "broken-log-axis" (a negative value on a logarithmic
  // axis), which the browser must report as not drawn.
  bool broken = false;
};

Document sample_document(const SampleOptions& options = {});

}  // namespace imulab::report::sample
