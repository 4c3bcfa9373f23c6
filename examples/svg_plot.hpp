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
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else
      o += c;
  }
  return o;
}

/// The XML declaration, the <svg> element of W x H and its title, on a white background.
inline void svg_begin(FILE* f, double W, double H, const std::string& title) {
  std::fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
  std::fprintf(f,
               "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" viewBox=\"0 0 %g %g\" "
               "font-family=\"sans-serif\" font-size=\"12\">\n",
               W, H, W, H);
  std::fprintf(f, "<title>%s</title>\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
               xml_escape(title).c_str());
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
  // No finite point (or one): a unit range, so an empty plot is still a valid file and every loop below ends.
  if (!(xmin <= xmax)) xmin = 0, xmax = 1;
  if (!(ymin <= ymax)) ymin = 0, ymax = 1;
  if (!(xmax > xmin)) xmax = xmin + std::max(1.0, std::fabs(xmin));
  if (!(ymax > ymin)) ymax = ymin + std::max(1.0, std::fabs(ymin));
  const double pad = 0.05 * (ymax - ymin);
  ymin -= pad;
  ymax += pad;
  const double W = 900, H = 480, L = 80, R = 170, T = 40, B = 60;
  auto X = [&](double x) { return L + (x - xmin) / (xmax - xmin) * (W - L - R); };
  auto Y = [&](double y) { return H - B - (y - ymin) / (ymax - ymin) * (H - T - B); };
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  svg_begin(f, W, H, title);
  for (const auto& b : bands) {
    const double x0 = X(std::max(b.x0, xmin)), x1 = X(std::min(b.x1, xmax));
    if (x1 <= x0) continue;
    std::fprintf(f,
                 "<g class=\"band\"><rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"%s\" "
                 "fill-opacity=\"0.35\"/><text x=\"%.2f\" y=\"%.2f\" text-anchor=\"middle\">%s</text></g>\n",
                 x0, T, x1 - x0, H - T - B, b.color.c_str(), 0.5 * (x0 + x1), T + 14, xml_escape(b.label).c_str());
  }
  // axes and ticks
  std::fprintf(f,
               "<g class=\"axes\" stroke=\"black\"><line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\"/>"
               "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\"/></g>\n",
               L, H - B, W - R, H - B, L, T, L, H - B);
  double xs = integer_x ? std::max(1.0, std::round(nice_step(xmax - xmin))) : nice_step(xmax - xmin);
  double ys = nice_step(ymax - ymin);
  // At most about 12 ticks per axis whatever the data (a step too small for the range would never end the loops).
  if (!(xs > 0) || !std::isfinite(xs) || (xmax - xmin) / xs > 12) xs = (xmax - xmin) / 6;
  if (!(ys > 0) || !std::isfinite(ys) || (ymax - ymin) / ys > 12) ys = (ymax - ymin) / 6;
  auto clean = [](double v, double step) { return std::fabs(v) < 1e-9 * step ? 0.0 : v; };
  for (int n = 0; n <= 13; ++n)
    if (const double x = (std::ceil(xmin / xs) + n) * xs; x <= xmax + 1e-9 * xs)
      std::fprintf(f,
                   "<line x1=\"%.2f\" y1=\"%g\" x2=\"%.2f\" y2=\"%g\" stroke=\"black\"/><text x=\"%.2f\" "
                   "y=\"%g\" text-anchor=\"middle\">%g</text>\n",
                   X(x), H - B, X(x), H - B + 5, X(x), H - B + 18, clean(x, xs));
  for (int n = 0; n <= 13; ++n)
    if (const double y = (std::ceil(ymin / ys) + n) * ys; y <= ymax + 1e-9 * ys)
      std::fprintf(f,
                   "<line x1=\"%g\" y1=\"%.2f\" x2=\"%g\" y2=\"%.2f\" stroke=\"#ddd\"/><text x=\"%g\" y=\"%.2f\" "
                   "text-anchor=\"end\">%g</text>\n",
                   L, Y(y), W - R, Y(y), L - 6, Y(y) + 4, clean(y, ys));
  std::fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">%s</text>\n", 0.5 * (L + W - R), H - 15,
               xml_escape(xlabel).c_str());
  std::fprintf(f, "<text x=\"18\" y=\"%g\" text-anchor=\"middle\" transform=\"rotate(-90 18 %g)\">%s</text>\n",
               0.5 * (T + H - B), 0.5 * (T + H - B), xml_escape(ylabel).c_str());
  std::fprintf(f, "<text x=\"%g\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">%s</text>\n", 0.5 * W,
               xml_escape(title).c_str());
  for (const auto& h : hlines)
    std::fprintf(f,
                 "<g class=\"hline\"><line x1=\"%g\" y1=\"%.2f\" x2=\"%g\" y2=\"%.2f\" stroke=\"%s\" "
                 "stroke-dasharray=\"6 4\"/><text x=\"%g\" y=\"%.2f\">%s</text></g>\n",
                 L, Y(h.y), W - R, Y(h.y), h.color.c_str(), W - R + 4, Y(h.y) + 4, xml_escape(h.label).c_str());
  int k = 0;
  for (const auto& s : series) {
    std::fprintf(f,
                 "<g class=\"series\" id=\"%s\"><polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.6\" "
                 "points=\"",
                 xml_escape(s.name).c_str(), s.color.c_str());
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (std::isfinite(s.y[i])) std::fprintf(f, "%.2f,%.2f ", X(s.x[i]), Y(s.y[i]));
    std::fprintf(f, "\"/>");
    if (s.markers)
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (std::isfinite(s.y[i]))
          std::fprintf(f, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"3\" fill=\"%s\"/>", X(s.x[i]), Y(s.y[i]),
                       s.color.c_str());
    std::fprintf(f,
                 "</g>\n<g class=\"legend\"><line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" "
                 "stroke-width=\"3\"/><text x=\"%g\" y=\"%g\">%s</text></g>\n",
                 W - R + 10, T + 30 + 18.0 * k, W - R + 35, T + 30 + 18.0 * k, s.color.c_str(), W - R + 40,
                 T + 34 + 18.0 * k, xml_escape(s.name).c_str());
    ++k;
  }
  std::fprintf(f, "</svg>\n");
  const bool written = !std::ferror(f);
  return std::fclose(f) == 0 && written;
}

/// One group of a histogram: the values and how to draw them.
struct HistogramGroup {
  std::string name, color;
  std::vector<double> values;
};

/// A histogram as SVG: the groups' values counted in `bins` equal bins of log10(value) between log10(lo) and
/// log10(hi) (values outside go to the first or last bin), one bar per group and bin (class "bar", side by side), and
/// dashed vertical marks (class "mark") at the given values. False when the file could not be written.
inline bool write_svg_histogram(const std::string& path, const std::string& title, const std::string& xlabel,
                                const std::vector<HistogramGroup>& groups, double lo, double hi, int bins,
                                const std::vector<HLine>& marks = {}) {
  if (!(lo > 0) || !(hi > lo) || bins < 1 || groups.empty()) return false;
  const double llo = std::log10(lo), lhi = std::log10(hi);
  std::vector<std::vector<int>> count(groups.size(), std::vector<int>(static_cast<std::size_t>(bins), 0));
  int cmax = 1;
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (double v : groups[g].values) {
      if (!std::isfinite(v)) continue;
      const double u = v > 0 ? (std::log10(v) - llo) / (lhi - llo) * bins : 0.0;
      const int b = u < 0 ? 0 : (u >= bins ? bins - 1 : int(u));
      cmax = std::max(cmax, ++count[g][static_cast<std::size_t>(b)]);
    }
  const double W = 900, H = 480, L = 80, R = 190, T = 40, B = 60;
  auto X = [&](double lv) { return L + (lv - llo) / (lhi - llo) * (W - L - R); };
  auto Y = [&](double c) { return H - B - c / (1.05 * cmax) * (H - T - B); };
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  svg_begin(f, W, H, title);
  std::fprintf(f,
               "<g class=\"axes\" stroke=\"black\"><line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\"/>"
               "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\"/></g>\n",
               L, H - B, W - R, H - B, L, T, L, H - B);
  // x ticks at 1, 2, 5 x 10^k inside [lo, hi]
  for (int e = int(std::floor(llo)); e <= int(std::ceil(lhi)); ++e)
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * std::pow(10.0, e);
      if (v < lo * (1 - 1e-9) || v > hi * (1 + 1e-9)) continue;
      std::fprintf(f,
                   "<line x1=\"%.2f\" y1=\"%g\" x2=\"%.2f\" y2=\"%g\" stroke=\"black\"/><text x=\"%.2f\" "
                   "y=\"%g\" text-anchor=\"middle\">%g</text>\n",
                   X(std::log10(v)), H - B, X(std::log10(v)), H - B + 5, X(std::log10(v)), H - B + 18, v);
    }
  const double ys = std::max(1.0, std::round(nice_step(1.05 * cmax)));
  for (int n = 0; n <= 13 && n * ys <= 1.05 * cmax; ++n)
    std::fprintf(f,
                 "<line x1=\"%g\" y1=\"%.2f\" x2=\"%g\" y2=\"%.2f\" stroke=\"#ddd\"/><text x=\"%g\" y=\"%.2f\" "
                 "text-anchor=\"end\">%g</text>\n",
                 L, Y(n * ys), W - R, Y(n * ys), L - 6, Y(n * ys) + 4, n * ys);
  std::fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">%s</text>\n", 0.5 * (L + W - R), H - 15,
               xml_escape(xlabel).c_str());
  std::fprintf(f, "<text x=\"18\" y=\"%g\" text-anchor=\"middle\" transform=\"rotate(-90 18 %g)\">count</text>\n",
               0.5 * (T + H - B), 0.5 * (T + H - B));
  std::fprintf(f, "<text x=\"%g\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">%s</text>\n", 0.5 * W,
               xml_escape(title).c_str());
  const double bw = (W - L - R) / bins, gw = bw / double(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    std::fprintf(f, "<g class=\"group\" id=\"%s\">", xml_escape(groups[g].name).c_str());
    for (int b = 0; b < bins; ++b) {
      const int c = count[g][static_cast<std::size_t>(b)];
      if (c == 0) continue;
      std::fprintf(f, "<rect class=\"bar\" x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"%s\"/>",
                   L + b * bw + double(g) * gw, Y(c), gw, H - B - Y(c), groups[g].color.c_str());
    }
    std::fprintf(f,
                 "</g>\n<g class=\"legend\"><rect x=\"%g\" y=\"%g\" width=\"20\" height=\"10\" fill=\"%s\"/>"
                 "<text x=\"%g\" y=\"%g\">%s</text></g>\n",
                 W - R + 10, T + 25 + 18.0 * double(g), groups[g].color.c_str(), W - R + 35, T + 34 + 18.0 * double(g),
                 xml_escape(groups[g].name).c_str());
  }
  for (const auto& m : marks) {
    if (!(m.y >= lo && m.y <= hi)) continue;
    std::fprintf(f,
                 "<g class=\"mark\"><line x1=\"%.2f\" y1=\"%g\" x2=\"%.2f\" y2=\"%g\" stroke=\"%s\" "
                 "stroke-dasharray=\"6 4\"/><text x=\"%.2f\" y=\"%g\">%s</text></g>\n",
                 X(std::log10(m.y)), T, X(std::log10(m.y)), H - B, m.color.c_str(), X(std::log10(m.y)) + 3, T + 12,
                 xml_escape(m.label).c_str());
  }
  std::fprintf(f, "</svg>\n");
  const bool written = !std::ferror(f);
  return std::fclose(f) == 0 && written;
}

}  // namespace examples
}  // namespace coopkin
