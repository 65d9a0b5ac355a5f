#include "integrate/compare_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

namespace radray {

namespace {

/// The classic 5x8 ASCII font (glyphs 32..126), five columns each, bit 0 the top row;
/// rows 0-6 sit above the baseline, row 7 is the descender.
constexpr uint8_t kFont5x8[95][5] = {
    {0x00, 0x00, 0x00, 0x00, 0x00}, {0x00, 0x00, 0x5F, 0x00, 0x00}, {0x00, 0x07, 0x00, 0x07, 0x00},
    {0x14, 0x7F, 0x14, 0x7F, 0x14}, {0x24, 0x2A, 0x7F, 0x2A, 0x12}, {0x23, 0x13, 0x08, 0x64, 0x62},
    {0x36, 0x49, 0x56, 0x20, 0x50}, {0x00, 0x08, 0x07, 0x03, 0x00}, {0x00, 0x1C, 0x22, 0x41, 0x00},
    {0x00, 0x41, 0x22, 0x1C, 0x00}, {0x2A, 0x1C, 0x7F, 0x1C, 0x2A}, {0x08, 0x08, 0x3E, 0x08, 0x08},
    {0x00, 0x80, 0x70, 0x30, 0x00}, {0x08, 0x08, 0x08, 0x08, 0x08}, {0x00, 0x00, 0x60, 0x60, 0x00},
    {0x20, 0x10, 0x08, 0x04, 0x02}, {0x3E, 0x51, 0x49, 0x45, 0x3E}, {0x00, 0x42, 0x7F, 0x40, 0x00},
    {0x72, 0x49, 0x49, 0x49, 0x46}, {0x21, 0x41, 0x49, 0x4D, 0x33}, {0x18, 0x14, 0x12, 0x7F, 0x10},
    {0x27, 0x45, 0x45, 0x45, 0x39}, {0x3C, 0x4A, 0x49, 0x49, 0x31}, {0x41, 0x21, 0x11, 0x09, 0x07},
    {0x36, 0x49, 0x49, 0x49, 0x36}, {0x46, 0x49, 0x49, 0x29, 0x1E}, {0x00, 0x00, 0x14, 0x00, 0x00},
    {0x00, 0x40, 0x34, 0x00, 0x00}, {0x00, 0x08, 0x14, 0x22, 0x41}, {0x14, 0x14, 0x14, 0x14, 0x14},
    {0x00, 0x41, 0x22, 0x14, 0x08}, {0x02, 0x01, 0x59, 0x09, 0x06}, {0x3E, 0x41, 0x5D, 0x59, 0x4E},
    {0x7C, 0x12, 0x11, 0x12, 0x7C}, {0x7F, 0x49, 0x49, 0x49, 0x36}, {0x3E, 0x41, 0x41, 0x41, 0x22},
    {0x7F, 0x41, 0x41, 0x41, 0x3E}, {0x7F, 0x49, 0x49, 0x49, 0x41}, {0x7F, 0x09, 0x09, 0x09, 0x01},
    {0x3E, 0x41, 0x41, 0x51, 0x73}, {0x7F, 0x08, 0x08, 0x08, 0x7F}, {0x00, 0x41, 0x7F, 0x41, 0x00},
    {0x20, 0x40, 0x41, 0x3F, 0x01}, {0x7F, 0x08, 0x14, 0x22, 0x41}, {0x7F, 0x40, 0x40, 0x40, 0x40},
    {0x7F, 0x02, 0x1C, 0x02, 0x7F}, {0x7F, 0x04, 0x08, 0x10, 0x7F}, {0x3E, 0x41, 0x41, 0x41, 0x3E},
    {0x7F, 0x09, 0x09, 0x09, 0x06}, {0x3E, 0x41, 0x51, 0x21, 0x5E}, {0x7F, 0x09, 0x19, 0x29, 0x46},
    {0x26, 0x49, 0x49, 0x49, 0x32}, {0x03, 0x01, 0x7F, 0x01, 0x03}, {0x3F, 0x40, 0x40, 0x40, 0x3F},
    {0x1F, 0x20, 0x40, 0x20, 0x1F}, {0x3F, 0x40, 0x38, 0x40, 0x3F}, {0x63, 0x14, 0x08, 0x14, 0x63},
    {0x03, 0x04, 0x78, 0x04, 0x03}, {0x61, 0x59, 0x49, 0x4D, 0x43}, {0x00, 0x7F, 0x41, 0x41, 0x41},
    {0x02, 0x04, 0x08, 0x10, 0x20}, {0x00, 0x41, 0x41, 0x41, 0x7F}, {0x04, 0x02, 0x01, 0x02, 0x04},
    {0x40, 0x40, 0x40, 0x40, 0x40}, {0x00, 0x03, 0x07, 0x08, 0x00}, {0x20, 0x54, 0x54, 0x78, 0x40},
    {0x7F, 0x28, 0x44, 0x44, 0x38}, {0x38, 0x44, 0x44, 0x44, 0x28}, {0x38, 0x44, 0x44, 0x28, 0x7F},
    {0x38, 0x54, 0x54, 0x54, 0x18}, {0x00, 0x08, 0x7E, 0x09, 0x02}, {0x18, 0xA4, 0xA4, 0x9C, 0x78},
    {0x7F, 0x08, 0x04, 0x04, 0x78}, {0x00, 0x44, 0x7D, 0x40, 0x00}, {0x20, 0x40, 0x40, 0x3D, 0x00},
    {0x7F, 0x10, 0x28, 0x44, 0x00}, {0x00, 0x41, 0x7F, 0x40, 0x00}, {0x7C, 0x04, 0x78, 0x04, 0x78},
    {0x7C, 0x08, 0x04, 0x04, 0x78}, {0x38, 0x44, 0x44, 0x44, 0x38}, {0xFC, 0x18, 0x24, 0x24, 0x18},
    {0x18, 0x24, 0x24, 0x18, 0xFC}, {0x7C, 0x08, 0x04, 0x04, 0x08}, {0x48, 0x54, 0x54, 0x54, 0x24},
    {0x04, 0x04, 0x3F, 0x44, 0x24}, {0x3C, 0x40, 0x40, 0x20, 0x7C}, {0x1C, 0x20, 0x40, 0x20, 0x1C},
    {0x3C, 0x40, 0x30, 0x40, 0x3C}, {0x44, 0x28, 0x10, 0x28, 0x44}, {0x4C, 0x90, 0x90, 0x90, 0x7C},
    {0x44, 0x64, 0x54, 0x4C, 0x44}, {0x00, 0x08, 0x36, 0x41, 0x00}, {0x00, 0x00, 0x77, 0x00, 0x00},
    {0x00, 0x41, 0x36, 0x08, 0x00}, {0x02, 0x01, 0x02, 0x04, 0x02},
};

/// Bitmap text: the integer scale for a nominal text height, and a string's advance.
int fontScale(double size) { return std::max(1, static_cast<int>(std::lround(size / 7.5))); }
double textWidth(const std::string& s, double size) {
  const int k = fontScale(size);
  return s.empty() ? 0.0 : 6.0 * k * static_cast<double>(s.size()) - k;
}

float srgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

/// An sRGB canvas with coverage-weighted ("over") painting.
class Canvas {
 public:
  Canvas(int w, int h) : mW(w), mH(h), mPx(static_cast<size_t>(w) * h, SrgbColor{1, 1, 1}) {}

  void blend(int x, int y, SrgbColor c, double a) {
    if (x < 0 || y < 0 || x >= mW || y >= mH || a <= 0.0) return;
    a = std::min(a, 1.0);
    SrgbColor& p = mPx[static_cast<size_t>(y) * mW + x];
    p.r = static_cast<float>(p.r + (c.r - p.r) * a);
    p.g = static_cast<float>(p.g + (c.g - p.g) * a);
    p.b = static_cast<float>(p.b + (c.b - p.b) * a);
  }

  /// Distance-to-segment coverage: a line of `width` pixels with a soft 1-pixel edge.
  void line(double x0, double y0, double x1, double y1, double width, SrgbColor c) {
    const double hw = 0.5 * width;
    const int xa = static_cast<int>(std::floor(std::min(x0, x1) - hw - 1)),
              xb = static_cast<int>(std::ceil(std::max(x0, x1) + hw + 1));
    const int ya = static_cast<int>(std::floor(std::min(y0, y1) - hw - 1)),
              yb = static_cast<int>(std::ceil(std::max(y0, y1) + hw + 1));
    const double dx = x1 - x0, dy = y1 - y0, len2 = dx * dx + dy * dy;
    for (int y = std::max(ya, 0); y <= std::min(yb, mH - 1); ++y)
      for (int x = std::max(xa, 0); x <= std::min(xb, mW - 1); ++x) {
        const double px = x + 0.5, py = y + 0.5;
        double t = len2 > 0 ? ((px - x0) * dx + (py - y0) * dy) / len2 : 0.0;
        t = std::clamp(t, 0.0, 1.0);
        const double ex = px - (x0 + t * dx), ey = py - (y0 + t * dy);
        const double d = std::sqrt(ex * ex + ey * ey);
        blend(x, y, c, std::clamp(hw + 0.5 - d, 0.0, 1.0));
      }
  }

  void disc(double cx, double cy, double r, SrgbColor c) {
    for (int y = std::max(0, static_cast<int>(cy - r - 1));
         y <= std::min(mH - 1, static_cast<int>(cy + r + 1)); ++y)
      for (int x = std::max(0, static_cast<int>(cx - r - 1));
           x <= std::min(mW - 1, static_cast<int>(cx + r + 1)); ++x) {
        const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
        blend(x, y, c, std::clamp(r + 0.5 - d, 0.0, 1.0));
      }
  }

  /// Exact area coverage of an axis-aligned rectangle.
  void fillRect(double x, double y, double w, double h, SrgbColor c) {
    for (int py = std::max(0, static_cast<int>(std::floor(y)));
         py < std::min(mH, static_cast<int>(std::ceil(y + h))); ++py)
      for (int px = std::max(0, static_cast<int>(std::floor(x)));
           px < std::min(mW, static_cast<int>(std::ceil(x + w))); ++px) {
        const double cx = std::min(px + 1.0, x + w) - std::max<double>(px, x);
        const double cy = std::min(py + 1.0, y + h) - std::max<double>(py, y);
        blend(px, py, c, std::max(0.0, cx) * std::max(0.0, cy));
      }
  }

  /// Bitmap text; (x, y) is the anchor on the baseline (SVG's convention).
  void text(double x, double y, const std::string& s, double size, int anchor, bool vertical, SrgbColor c) {
    const int k = fontScale(size);
    const double w = textWidth(s, size);
    const double start = anchor < 0 ? 0.0 : anchor == 0 ? -0.5 * w : -w;  // along the text
    const int bx = static_cast<int>(std::lround(x)), by = static_cast<int>(std::lround(y));
    for (size_t i = 0; i < s.size(); ++i) {
      const unsigned char ch = static_cast<unsigned char>(s[i]);
      const uint8_t* g = kFont5x8[(ch >= 32 && ch <= 126) ? ch - 32 : '?' - 32];
      for (int col = 0; col < 5; ++col)
        for (int row = 0; row < 8; ++row) {
          if (!(g[col] >> row & 1)) continue;
          const int u =
              static_cast<int>(std::lround(start)) + static_cast<int>(i) * 6 * k + col * k;  // along
          const int v = (row - 7) * k;  // down from the baseline
          for (int a = 0; a < k; ++a)
            for (int b = 0; b < k; ++b) {
              if (vertical)
                blend(bx + v + b, by - u - a - 1, c, 1.0);
              else
                blend(bx + u + a, by + v + b, c, 1.0);
            }
        }
    }
  }

  Image toImage() const {
    Image img(mW, mH, {"R", "G", "B"});
    for (int y = 0; y < mH; ++y)
      for (int x = 0; x < mW; ++x) {
        const SrgbColor& p = mPx[static_cast<size_t>(y) * mW + x];
        img.at(x, y, 0) = srgbToLinear(p.r);
        img.at(x, y, 1) = srgbToLinear(p.g);
        img.at(x, y, 2) = srgbToLinear(p.b);
      }
    return img;
  }

 private:
  int mW, mH;
  std::vector<SrgbColor> mPx;
};

SrgbColor fromHex(uint32_t h) {
  return {((h >> 16) & 255) / 255.0f, ((h >> 8) & 255) / 255.0f, (h & 255) / 255.0f};
}

/// "0.01", "0.1", "1", "10", "100" inside [-2, 2], else "1e-3" style.
std::string decadeLabel(int k) {
  if (k >= -2 && k <= 2) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%g", std::pow(10.0, k));
    return buf;
  }
  return "1e" + std::to_string(k);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

}  // namespace

SrgbColor inferno(double t) {
  static const uint32_t kStops[11] = {0x000004, 0x160b39, 0x420a68, 0x6a176e, 0x932667, 0xbc3754,
                                      0xdd513a, 0xf37819, 0xfca50a, 0xf6d746, 0xfcffa4};
  if (!(t >= 0.0)) t = 0.0;  // NaN -> 0
  t = std::min(t, 1.0) * 10.0;
  const int i = std::min(9, static_cast<int>(t));
  const double f = t - i;
  const SrgbColor a = fromHex(kStops[i]), b = fromHex(kStops[i + 1]);
  return {static_cast<float>(a.r + (b.r - a.r) * f), static_cast<float>(a.g + (b.g - a.g) * f),
          static_cast<float>(a.b + (b.b - a.b) * f)};
}

std::string hexColor(SrgbColor c) {
  auto q = [](float v) { return static_cast<int>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); };
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", q(c.r), q(c.g), q(c.b));
  return buf;
}

double ErrorScale::position(double e) const {
  if (!(e > lo)) return 0.0;
  return std::clamp((std::log10(e) - std::log10(lo)) / (std::log10(hi) - std::log10(lo)), 0.0, 1.0);
}

Image falseColor(const Image& map, const ErrorScale& scale) {
  Image img(map.width(), map.height(), {"R", "G", "B"});
  for (int y = 0; y < map.height(); ++y)
    for (int x = 0; x < map.width(); ++x) {
      const SrgbColor c = inferno(scale.position(map.at(x, y, 0)));
      img.at(x, y, 0) = srgbToLinear(c.r);
      img.at(x, y, 1) = srgbToLinear(c.g);
      img.at(x, y, 2) = srgbToLinear(c.b);
    }
  return img;
}

Image colorBar(const ErrorScale& scale, int width, int height) {
  Canvas cv(width, height);
  const double margin = 24, barTop = 4, barH = std::max(8.0, height - 26.0);
  const double barW = width - 2 * margin;
  for (int x = 0; x < static_cast<int>(barW); ++x)
    cv.fillRect(margin + x, barTop, 1, barH, inferno((x + 0.5) / barW));
  const int k0 = static_cast<int>(std::ceil(std::log10(scale.lo) - 1e-9)),
            k1 = static_cast<int>(std::floor(std::log10(scale.hi) + 1e-9));
  for (int k = k0; k <= k1; ++k) {
    const double x = margin + barW * scale.position(std::pow(10.0, k) * (1 + 1e-12));
    cv.line(x, barTop + barH, x, barTop + barH + 5, 1, {0, 0, 0});
    cv.text(x, height - 3, decadeLabel(k), 12, 0, false, {0, 0, 0});
  }
  return cv.toImage();
}

SrgbColor seriesColor(int i) {
  static const uint32_t kPalette[] = {0x0072b2, 0xd55e00, 0x009e73, 0xcc79a7,
                                      0xe69f00, 0x56b4e9, 0xf0e442, 0x000000};
  return fromHex(kPalette[i % 8]);
}

std::vector<PlotShape> layoutLogLogPlot(const PlotSpec& spec) {
  std::vector<PlotShape> out;
  const SrgbColor black{0, 0, 0}, grid{0.85f, 0.85f, 0.85f}, minorGrid{0.94f, 0.94f, 0.94f};
  // The data's range in decades.
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const auto& s : spec.series)
    for (const auto& p : s.points)
      if (p[0] > 0 && p[1] > 0 && std::isfinite(p[0]) && std::isfinite(p[1])) {
        xmin = std::min(xmin, p[0]), xmax = std::max(xmax, p[0]);
        ymin = std::min(ymin, p[1]), ymax = std::max(ymax, p[1]);
      }
  if (!std::isfinite(xmin)) xmin = 0.1, xmax = 10, ymin = 1e-3, ymax = 1;
  int kx0 = static_cast<int>(std::floor(std::log10(xmin))),
      kx1 = static_cast<int>(std::ceil(std::log10(xmax)));
  int ky0 = static_cast<int>(std::floor(std::log10(ymin))),
      ky1 = static_cast<int>(std::ceil(std::log10(ymax)));
  if (kx1 <= kx0) kx1 = kx0 + 1;
  if (ky1 <= ky0) ky1 = ky0 + 1;

  // Plot area; the legend sits to its right.
  double legendW = 0;
  for (const auto& s : spec.series) legendW = std::max(legendW, textWidth(s.name, 13));
  legendW += 44;
  const double left = 78, top = 40, right = spec.width - legendW - 24, bottom = spec.height - 56;
  auto X = [&](double v) { return left + (std::log10(v) - kx0) / (kx1 - kx0) * (right - left); };
  auto Y = [&](double v) { return bottom - (std::log10(v) - ky0) / (ky1 - ky0) * (bottom - top); };
  auto line = [&](double x0, double y0, double x1, double y1, double w, SrgbColor c) {
    PlotShape s;
    s.kind = PlotShape::Kind::Line;
    s.x0 = x0, s.y0 = y0, s.x1 = x1, s.y1 = y1, s.width = w, s.color = c;
    out.push_back(s);
  };
  auto text = [&](double x, double y, const std::string& t, double size, int anchor, bool vertical = false) {
    PlotShape s;
    s.kind = PlotShape::Kind::Text;
    s.x0 = x, s.y0 = y, s.text = t, s.size = size, s.anchor = anchor, s.vertical = vertical, s.color = black;
    out.push_back(s);
  };

  // Grid: minor lines at 2..9 x 10^k, major at the decades.
  const int xStep = (kx1 - kx0) > 8 ? 2 : 1, yStep = (ky1 - ky0) > 8 ? 2 : 1;
  for (int k = kx0; k < kx1; ++k)
    for (int m = 2; m <= 9; ++m)
      line(X(m * std::pow(10.0, k)), top, X(m * std::pow(10.0, k)), bottom, 1, minorGrid);
  for (int k = ky0; k < ky1; ++k)
    for (int m = 2; m <= 9; ++m)
      line(left, Y(m * std::pow(10.0, k)), right, Y(m * std::pow(10.0, k)), 1, minorGrid);
  for (int k = kx0; k <= kx1; ++k) {
    const double x = X(std::pow(10.0, k));
    line(x, top, x, bottom, 1, grid);
    line(x, bottom, x, bottom + 6, 1, black);
    if ((k - kx0) % xStep == 0) text(x, bottom + 22, decadeLabel(k), 13, 0);
  }
  for (int k = ky0; k <= ky1; ++k) {
    const double y = Y(std::pow(10.0, k));
    line(left, y, right, y, 1, grid);
    line(left - 6, y, left, y, 1, black);
    if ((k - ky0) % yStep == 0) text(left - 10, y + 5, decadeLabel(k), 13, 1);
  }
  // Axes box, labels, title.
  PlotShape box;
  box.kind = PlotShape::Kind::Rect;
  box.x0 = left, box.y0 = top, box.x1 = right - left, box.y1 = bottom - top, box.width = 1.5,
  box.color = black;
  out.push_back(box);
  text(0.5 * (left + right), spec.height - 14, spec.xLabel, 14, 0);
  text(20, 0.5 * (top + bottom), spec.yLabel, 14, 0, true);
  if (!spec.title.empty()) text(0.5 * (left + right), 26, spec.title, 16, 0);

  // Series: a polyline and a marker at every point.
  for (size_t i = 0; i < spec.series.size(); ++i) {
    PlotShape poly;
    poly.kind = PlotShape::Kind::Polyline;
    poly.width = 2;
    poly.color = seriesColor(static_cast<int>(i));
    for (const auto& p : spec.series[i].points)
      if (p[0] > 0 && p[1] > 0 && std::isfinite(p[0]) && std::isfinite(p[1]))
        poly.points.push_back({X(p[0]), Y(p[1])});
    for (const auto& q : poly.points) {
      PlotShape c;
      c.kind = PlotShape::Kind::Circle;
      c.x0 = q[0], c.y0 = q[1], c.x1 = 4, c.color = poly.color;
      out.push_back(c);
    }
    out.insert(out.end() - static_cast<long>(poly.points.size()), poly);  // line under its markers
  }
  // Legend.
  const double lx = right + 16, ly = top + 4, rowH = 22;
  PlotShape frame;
  frame.kind = PlotShape::Kind::Rect;
  frame.x0 = lx, frame.y0 = ly, frame.x1 = legendW, frame.y1 = rowH * spec.series.size() + 10;
  frame.width = 1, frame.color = {0.6f, 0.6f, 0.6f}, frame.filled = true, frame.fill = {1, 1, 1};
  out.push_back(frame);
  for (size_t i = 0; i < spec.series.size(); ++i) {
    const double y = ly + 16 + rowH * i;
    const SrgbColor c = seriesColor(static_cast<int>(i));
    line(lx + 8, y, lx + 32, y, 2, c);
    PlotShape m;
    m.kind = PlotShape::Kind::Circle;
    m.x0 = lx + 20, m.y0 = y, m.x1 = 4, m.color = c;
    out.push_back(m);
    text(lx + 38, y + 5, spec.series[i].name, 13, -1);
  }
  return out;
}

std::string plotToSvg(const PlotSpec& spec, const std::vector<PlotShape>& shapes) {
  std::string s =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
      std::to_string(spec.width) + "\" height=\"" + std::to_string(spec.height) + "\" viewBox=\"0 0 " +
      std::to_string(spec.width) + " " + std::to_string(spec.height) +
      "\" font-family=\"DejaVu Sans Mono, monospace\">\n";
  s += "<rect x=\"0\" y=\"0\" width=\"" + std::to_string(spec.width) + "\" height=\"" +
       std::to_string(spec.height) + "\" fill=\"#ffffff\"/>\n";
  for (const auto& p : shapes) {
    switch (p.kind) {
      case PlotShape::Kind::Line:
        s += "<line x1=\"" + num(p.x0) + "\" y1=\"" + num(p.y0) + "\" x2=\"" + num(p.x1) + "\" y2=\"" +
             num(p.y1) + "\" stroke=\"" + hexColor(p.color) + "\" stroke-width=\"" + num(p.width) + "\"/>\n";
        break;
      case PlotShape::Kind::Polyline: {
        s += "<polyline fill=\"none\" stroke=\"" + hexColor(p.color) + "\" stroke-width=\"" + num(p.width) +
             "\" points=\"";
        for (size_t i = 0; i < p.points.size(); ++i) {
          if (i) s += " ";
          s += num(p.points[i][0]);
          s += ",";
          s += num(p.points[i][1]);
        }
        s += "\"/>\n";
        break;
      }
      case PlotShape::Kind::Rect:
        s += "<rect x=\"" + num(p.x0) + "\" y=\"" + num(p.y0) + "\" width=\"" + num(p.x1) + "\" height=\"" +
             num(p.y1) + "\" fill=\"" + (p.filled ? hexColor(p.fill) : std::string("none")) + "\" stroke=\"" +
             hexColor(p.color) + "\" stroke-width=\"" + num(p.width) + "\"/>\n";
        break;
      case PlotShape::Kind::Circle:
        s += "<circle cx=\"" + num(p.x0) + "\" cy=\"" + num(p.y0) + "\" r=\"" + num(p.x1) + "\" fill=\"" +
             hexColor(p.color) + "\"/>\n";
        break;
      case PlotShape::Kind::Text: {
        const char* anchor = p.anchor < 0 ? "start" : p.anchor == 0 ? "middle" : "end";
        s += "<text x=\"" + num(p.x0) + "\" y=\"" + num(p.y0) + "\" font-size=\"" + num(p.size) +
             "\" text-anchor=\"" + anchor + "\" fill=\"" + hexColor(p.color) + "\"";
        if (p.vertical) s += " transform=\"rotate(-90 " + num(p.x0) + " " + num(p.y0) + ")\"";
        s += ">";
        s += escapeMarkup(p.text);
        s += "</text>\n";
        break;
      }
    }
  }
  s += "</svg>\n";
  return s;
}

Image plotToImage(const PlotSpec& spec, const std::vector<PlotShape>& shapes) {
  Canvas cv(spec.width, spec.height);
  for (const auto& p : shapes) {
    switch (p.kind) {
      case PlotShape::Kind::Line:
        cv.line(p.x0, p.y0, p.x1, p.y1, p.width, p.color);
        break;
      case PlotShape::Kind::Polyline:
        for (size_t i = 1; i < p.points.size(); ++i)
          cv.line(p.points[i - 1][0], p.points[i - 1][1], p.points[i][0], p.points[i][1], p.width, p.color);
        break;
      case PlotShape::Kind::Rect:
        if (p.filled) cv.fillRect(p.x0, p.y0, p.x1, p.y1, p.fill);
        if (p.width > 0) {
          const double x1 = p.x0 + p.x1, y1 = p.y0 + p.y1;
          cv.line(p.x0, p.y0, x1, p.y0, p.width, p.color);
          cv.line(x1, p.y0, x1, y1, p.width, p.color);
          cv.line(x1, y1, p.x0, y1, p.width, p.color);
          cv.line(p.x0, y1, p.x0, p.y0, p.width, p.color);
        }
        break;
      case PlotShape::Kind::Circle:
        cv.disc(p.x0, p.y0, p.x1, p.color);
        break;
      case PlotShape::Kind::Text:
        cv.text(p.x0, p.y0, p.text, p.size, p.anchor, p.vertical, p.color);
        break;
    }
  }
  return cv.toImage();
}

std::string escapeMarkup(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      case '\'':
        o += "&#39;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

}  // namespace radray
