// The shared SVG drawing helpers of svg_draw.hpp.
#include "svg_draw.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace rotclean::svg {

std::string esc(const std::string& s) {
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
      default:
        o += c;
    }
  }
  return o;
}

// Long node names (exporters write GUIDs) are cut so titles stay inside their panel.
std::string shorten(const std::string& s, std::size_t n) {
  return s.size() <= n ? s : s.substr(0, n - 1) + "~";
}

std::string num(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string general(double v) {
  char buf[64];
  // Whole numbers of five digits and more in full (a byte count reads better as 20000 than 2e+04).
  const bool whole = std::fabs(v) >= 1e4 && std::fabs(v) < 1e15 && v == std::floor(v);
  std::snprintf(buf, sizeof buf, whole ? "%.0f" : "%.4g", v);
  return buf;
}

void svg_open(std::ostringstream& o, double width, double height) {
  o << "<?xml version='1.0' encoding='UTF-8'?>\n"
    << "<svg xmlns='http://www.w3.org/2000/svg' width='" << num(width, 0) << "' height='"
    << num(height, 0) << "' viewBox='0 0 " << num(width, 0) << ' ' << num(height, 0)
    << "' font-family='DejaVu Sans, Arial, sans-serif'>\n"
    << "<rect width='100%' height='100%' fill='white'/>\n";
}

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `count` ticks over `range`.
double nice_step(double range, int count) {
  if (!(range > 0.0)) return 1.0;
  const double raw = range / count;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * p;
}

double Axes::px(double x) const {
  if (log_x) {
    const double v = std::log10(std::max(x, x0));
    return box.x + (v - std::log10(x0)) / (std::log10(x1) - std::log10(x0)) * box.w;
  }
  return box.x + (x - x0) / (x1 - x0) * box.w;
}

double Axes::py(double y) const {
  if (log_floor > 0.0) {
    const double v = std::log10(std::max(y, log_floor));
    return box.y + box.h - (v - std::log10(y0)) / (std::log10(y1) - std::log10(y0)) * box.h;
  }
  return box.y + box.h - (y - y0) / (y1 - y0) * box.h;
}

std::vector<double> log_ticks(double lo, double hi) {
  std::vector<double> ticks;
  if (!(lo > 0.0) || !(hi >= lo)) return ticks;
  const bool fine = hi / lo <= 100.0 * (1.0 + 1e-9);
  for (double p = std::pow(10.0, std::floor(std::log10(lo))); p <= hi * (1.0 + 1e-9); p *= 10.0)
    for (double m : fine ? std::vector<double>{1, 2, 5} : std::vector<double>{1})
      if (m * p >= lo * (1.0 - 1e-9) && m * p <= hi * (1.0 + 1e-9)) ticks.push_back(m * p);
  return ticks;
}

void axes_frame(std::ostringstream& o, const Axes& a, const std::string& xlabel,
                const std::string& ylabel, bool y_from_zero) {
  o << "<rect x='" << num(a.box.x) << "' y='" << num(a.box.y) << "' width='" << num(a.box.w)
    << "' height='" << num(a.box.h) << "' fill='#fcfcfc' stroke='#888' stroke-width='1'/>\n";
  std::vector<double> xticks;
  if (a.log_x) {
    xticks = log_ticks(a.x0, a.x1);
  } else {
    const double xs = nice_step(a.x1 - a.x0, 6);
    for (double x = std::ceil(a.x0 / xs - 1e-9) * xs; x <= a.x1 + 1e-9 * xs; x += xs)
      xticks.push_back(x);
  }
  for (double x : xticks) {
    const double X = a.px(x);
    o << "<line x1='" << num(X) << "' y1='" << num(a.box.y) << "' x2='" << num(X) << "' y2='"
      << num(a.box.y + a.box.h) << "' stroke='#e4e4e4'/>"
      << "<text x='" << num(X) << "' y='" << num(a.box.y + a.box.h + 13)
      << "' text-anchor='middle' font-size='11'>" << general(std::fabs(x) < 1e-12 ? 0 : x)
      << "</text>\n";
  }
  std::vector<double> yticks;
  if (a.log_floor > 0.0) {
    yticks = log_ticks(a.y0, a.y1);
  } else {
    const double ys = nice_step(a.y1 - a.y0, 4);
    for (double y = (y_from_zero ? 0.0 : std::ceil(a.y0 / ys - 1e-9) * ys); y <= a.y1 + 1e-9 * ys;
         y += ys)
      yticks.push_back(std::fabs(y) < 1e-12 * ys ? 0.0 : y);
  }
  for (double y : yticks) {
    const double Y = a.py(y);
    o << "<line x1='" << num(a.box.x) << "' y1='" << num(Y) << "' x2='" << num(a.box.x + a.box.w)
      << "' y2='" << num(Y) << "' stroke='#e4e4e4'/>"
      << "<text x='" << num(a.box.x - 4) << "' y='" << num(Y + 4)
      << "' text-anchor='end' font-size='11'>" << general(y) << "</text>\n";
  }
  o << "<text x='" << num(a.box.x + a.box.w / 2) << "' y='" << num(a.box.y + a.box.h + 27)
    << "' text-anchor='middle' font-size='11' fill='#444'>" << esc(xlabel) << "</text>\n";
  const double lx = a.box.x - 46, ly = a.box.y + a.box.h / 2;
  o << "<text x='" << num(lx) << "' y='" << num(ly) << "' text-anchor='middle' font-size='11' "
    << "fill='#444' transform='rotate(-90 " << num(lx) << " " << num(ly) << ")'>" << esc(ylabel)
    << "</text>\n";
}

}  // namespace rotclean::svg
