#pragma once
/// Line plots as PNG (cairo): one panel, several labelled series, axes with
/// ticks and labels, a legend. For the sweep's results against impact velocity.
#include <filesystem>
#include <string>
#include <vector>

namespace lamina {

struct XySeries {
  std::string label;
  std::vector<double> x, y;
};

struct XyPlot {
  std::string title, x_label, y_label;
  std::vector<XySeries> series;
};

/// Draw the plot into `png` (written atomically); IoError if it cannot be written.
void write_xy_plot(const XyPlot& plot, const std::filesystem::path& png);

}  // namespace lamina
