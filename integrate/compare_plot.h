// Pictures for `radray compare`: a perceptual colour map for error maps and a log-log
// plot of error against time, drawn once as a list of shapes and emitted both as
// hand-written SVG and as a raster image (our own anti-aliased rasterizer and a built-in
// 5x8 bitmap font: no dependency beyond the standard library).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "radray/image.h"

namespace radray {

/// Text made safe inside HTML and SVG (elements and quoted attributes).
std::string escapeMarkup(const std::string& s);

/// An sRGB colour, components in [0, 1] (display-referred, as SVG and HTML use them).
struct SrgbColor {
  float r = 0, g = 0, b = 0;
};

/// Matplotlib's "inferno" colour map (van der Walt and Smith 2015) at t in [0, 1]
/// (clamped): 11 published stops, linearly interpolated in sRGB.
SrgbColor inferno(double t);
/// "#rrggbb".
std::string hexColor(SrgbColor c);

/// The log scale error maps use: per-pixel relMSE `lo` maps to 0 and `hi` to 1 (log10).
struct ErrorScale {
  double lo = 1e-4;
  double hi = 1.0;
  double position(double relMse) const;  ///< in [0, 1]
};

/// A per-pixel relMSE map (one channel, as core/metrics' relMseMap returns) through the
/// colour map: an R, G, B linear image whose PNG (sRGB) shows the colour map's colours.
Image falseColor(const Image& relMseMap, const ErrorScale& scale);
/// A horizontal colour bar of the scale with decade labels, for the report.
Image colorBar(const ErrorScale& scale, int width, int height);

/// One series of the plot: a method's (seconds, relMSE) points, in ladder order.
struct PlotSeries {
  std::string name;
  std::vector<std::array<double, 2>> points;  ///< {x, y}; non-positive values are skipped
};

struct PlotSpec {
  std::string title;
  std::string xLabel = "wall time (s)";
  std::string yLabel = "relMSE";
  int width = 760;
  int height = 480;
  std::vector<PlotSeries> series;
};

/// The shapes of a plot, in pixels (y down), in drawing order.
struct PlotShape {
  enum class Kind { Line, Polyline, Rect, Circle, Text } kind = Kind::Line;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;      ///< line ends; rect corner + size; circle centre + radius (x1)
  double width = 1;                           ///< line width; rect stroke width (0 = none)
  SrgbColor color;                            ///< stroke / text / circle fill
  SrgbColor fill;                             ///< rect fill
  bool filled = false;                        ///< rect
  std::vector<std::array<double, 2>> points;  ///< polyline
  std::string text;
  double size = 12;       ///< text height in pixels
  int anchor = 0;         ///< text: -1 start, 0 middle, 1 end
  bool vertical = false;  ///< text rotated 90 degrees counter-clockwise
};

/// Lays out a log-log plot: decade ticks on both axes (the range widened to whole decades
/// around the data), grid lines, labels, one polyline with markers per series, a legend.
std::vector<PlotShape> layoutLogLogPlot(const PlotSpec& spec);
/// The shapes as a standalone SVG document.
std::string plotToSvg(const PlotSpec& spec, const std::vector<PlotShape>& shapes);
/// The shapes rasterized on white: an R, G, B linear image (its PNG shows the colours).
Image plotToImage(const PlotSpec& spec, const std::vector<PlotShape>& shapes);

/// The colour of series `i` (Okabe and Ito's colour-blind safe palette).
SrgbColor seriesColor(int i);

}  // namespace radray
