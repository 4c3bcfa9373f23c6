// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A minimal SVG line-plot writer for the examples (no plotting dependency): series as polylines, shaded time
// bands, horizontal reference lines, axes with ticks and labels.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace coopkin {
namespace examples {

struct Series {
  std::string name, color;
  std::vector<double> x, y;
  bool markers{false};
};
struct Band {
  double x0, x1;
  std::string label, color;
};
struct HLine {
  double y;
  std::string label, color;
};

inline std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

inline double nice_step(double range) {
  const double raw = range / 6.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return mag * (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10);
}

/// Write an SVG plot; returns false when the file cannot be opened, a write fails (e.g. a full disk) or closing it
/// fails (errno then says why).
inline bool write_svg_plot(const std::string& path, const std::string& title, const std::string& xlabel,
                           const std::string& ylabel, const std::vector<Series>& series,
                           const std::vector<Band>& bands = {}, const std::vector<HLine>& hlines = {},
                           bool integer_x = false) {
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto& s : series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      xmin = std::min(xmin, s.x[i]);
      xmax = std::max(xmax, s.x[i]);
      ymin = std::min(ymin, s.y[i]);
      ymax = std::max(ymax, s.y[i]);
    }
  for (const auto& h : hlines) {
    ymin = std::min(ymin, h.y);
    ymax = std::max(ymax, h.y);
  }
  if (!(xmax > xmin)) xmax = xmin + 1;
  if (!(ymax > ymin)) ymax = ymin + 1;
  const double pad = 0.05 * (ymax - ymin);
  ymin -= pad;
  ymax += pad;
  const double W = 900, H = 480, L = 80, R = 170, T = 40, B = 60;
  auto X = [&](double x) { return L + (x - xmin) / (xmax - xmin) * (W - L - R); };
  auto Y = [&](double y) { return H - B - (y - ymin) / (ymax - ymin) * (H - T - B); };
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  std::fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
  std::fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" viewBox=\"0 0 %g %g\" "
                  "font-family=\"sans-serif\" font-size=\"12\">\n", W, H, W, H);
  std::fprintf(f, "<title>%s</title>\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
               xml_escape(title).c_str());
  for (const auto& b : bands) {
    const double x0 = X(std::max(b.x0, xmin)), x1 = X(std::min(b.x1, xmax));
    if (x1 <= x0) continue;
    std::fprintf(f, "<g class=\"band\"><rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"%s\" "
                    "fill-opacity=\"0.35\"/><text x=\"%.2f\" y=\"%.2f\" text-anchor=\"middle\">%s</text></g>\n",
                 x0, T, x1 - x0, H - T - B, b.color.c_str(), 0.5 * (x0 + x1), T + 14, xml_escape(b.label).c_str());
  }
  // axes and ticks
  std::fprintf(f, "<g class=\"axes\" stroke=\"black\"><line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\"/>"
                  "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\"/></g>\n",
               L, H - B, W - R, H - B, L, T, L, H - B);
  const double xs = integer_x ? std::max(1.0, std::round(nice_step(xmax - xmin))) : nice_step(xmax - xmin);
  const double ys = nice_step(ymax - ymin);
  auto clean = [](double v, double step) { return std::fabs(v) < 1e-9 * step ? 0.0 : v; };
  for (double x = std::ceil(xmin / xs) * xs; x <= xmax + 1e-9; x += xs)
    std::fprintf(f, "<line x1=\"%.2f\" y1=\"%g\" x2=\"%.2f\" y2=\"%g\" stroke=\"black\"/><text x=\"%.2f\" "
                    "y=\"%g\" text-anchor=\"middle\">%g</text>\n", X(x), H - B, X(x), H - B + 5, X(x), H - B + 18,
                 clean(x, xs));
  for (double y = std::ceil(ymin / ys) * ys; y <= ymax + 1e-9; y += ys)
    std::fprintf(f, "<line x1=\"%g\" y1=\"%.2f\" x2=\"%g\" y2=\"%.2f\" stroke=\"#ddd\"/><text x=\"%g\" y=\"%.2f\" "
                    "text-anchor=\"end\">%g</text>\n", L, Y(y), W - R, Y(y), L - 6, Y(y) + 4, clean(y, ys));
  std::fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">%s</text>\n", 0.5 * (L + W - R), H - 15,
               xml_escape(xlabel).c_str());
  std::fprintf(f, "<text x=\"18\" y=\"%g\" text-anchor=\"middle\" transform=\"rotate(-90 18 %g)\">%s</text>\n",
               0.5 * (T + H - B), 0.5 * (T + H - B), xml_escape(ylabel).c_str());
  std::fprintf(f, "<text x=\"%g\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">%s</text>\n", 0.5 * W,
               xml_escape(title).c_str());
  for (const auto& h : hlines)
    std::fprintf(f, "<g class=\"hline\"><line x1=\"%g\" y1=\"%.2f\" x2=\"%g\" y2=\"%.2f\" stroke=\"%s\" "
                    "stroke-dasharray=\"6 4\"/><text x=\"%g\" y=\"%.2f\">%s</text></g>\n",
                 L, Y(h.y), W - R, Y(h.y), h.color.c_str(), W - R + 4, Y(h.y) + 4, xml_escape(h.label).c_str());
  int k = 0;
  for (const auto& s : series) {
    std::fprintf(f, "<g class=\"series\" id=\"%s\"><polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.6\" "
                    "points=\"", xml_escape(s.name).c_str(), s.color.c_str());
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (std::isfinite(s.y[i])) std::fprintf(f, "%.2f,%.2f ", X(s.x[i]), Y(s.y[i]));
    std::fprintf(f, "\"/>");
    if (s.markers)
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (std::isfinite(s.y[i]))
          std::fprintf(f, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"3\" fill=\"%s\"/>", X(s.x[i]), Y(s.y[i]), s.color.c_str());
    std::fprintf(f, "</g>\n<g class=\"legend\"><line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" "
                    "stroke-width=\"3\"/><text x=\"%g\" y=\"%g\">%s</text></g>\n",
                 W - R + 10, T + 30 + 18.0 * k, W - R + 35, T + 30 + 18.0 * k, s.color.c_str(), W - R + 40,
                 T + 34 + 18.0 * k, xml_escape(s.name).c_str());
    ++k;
  }
  std::fprintf(f, "</svg>\n");
  const bool written = !std::ferror(f);
  return std::fclose(f) == 0 && written;
}

}  // namespace examples
}  // namespace coopkin
