// The picture of a sweep (sweep.hpp): rotation bytes (y, log) against the error budget (x, log),
// one marker per budget joined by a line, each labelled with its bytes, and the source's bytes
// as a dashed line, so the knee of the curve (where a looser budget stops buying bytes) shows.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "rotclean/sweep.hpp"
#include "svg_draw.hpp"

namespace rotclean {
namespace {
using namespace svg;

constexpr const char* kCurveColor = "#1f77b4";
constexpr const char* kOverColor = "#d62728";  // a point whose final check found nodes over

// Powers of ten around [lo, hi] (lo > 0), at least one decade apart.
std::pair<double, double> decades(double lo, double hi) {
  double a = std::pow(10.0, std::floor(std::log10(lo)));
  double b = std::pow(10.0, std::ceil(std::log10(hi)));
  if (b <= a) b = a * 10.0;
  return {a, b};
}

std::string bytes_text(std::size_t bytes) {
  std::string digits = std::to_string(bytes), s;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) s += ',';
    s += digits[i];
  }
  return s + " B";
}

void curve(std::ostringstream& o, const SweepResult& r, const Axes& a) {
  o << "<polyline fill='none' stroke='" << kCurveColor << "' stroke-width='2' points='";
  for (const SweepPoint& p : r.points)
    o << num(a.px(p.max_error_mm)) << ',' << num(a.py(double(p.rotation_bytes_out))) << ' ';
  o << "'/>\n";
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    const SweepPoint& p = r.points[i];
    const double X = a.px(p.max_error_mm), Y = a.py(double(p.rotation_bytes_out));
    const char* color = p.nodes_over_budget ? kOverColor : kCurveColor;
    o << "<circle cx='" << num(X) << "' cy='" << num(Y) << "' r='4' fill='" << color << "'/>\n";
    // Labels alternate above and below the line so neighbours do not overlap.
    const double dy = i % 2 == 0 ? -10 : 18;
    o << "<text x='" << num(X) << "' y='" << num(Y + dy) << "' font-size='11' "
      << "text-anchor='middle' fill='#222'>" << general(p.max_error_mm)
      << " mm: " << esc(bytes_text(p.rotation_bytes_out)) << "</text>\n";
  }
}

}  // namespace

std::string sweep_svg(const SweepResult& r, const SweepSvgOptions& options) {
  const double width = 900, height = 560;
  const Box box{90, 90, 760, 390};
  std::ostringstream o;
  svg_open(o, width, height);
  const std::string title = options.title.empty() ? "rotclean sweep: " + r.input : options.title;
  o << "<text x='20' y='28' font-size='18' font-weight='bold'>" << esc(shorten(title, 90))
    << "</text>\n";
  o << "<text x='20' y='48' font-size='12' fill='#444'>"
    << esc("rotation data bytes against the error budget (virtual vertices at " +
           general(r.options.shell_mm) + " mm, player " + to_string(r.options.player) +
           "); source: " + bytes_text(r.rotation_bytes_in) + ", " + std::to_string(r.channels) +
           " rotation channels")
    << "</text>\n";
  if (r.points.empty()) {
    o << "<text x='90' y='120' font-size='13'>no budgets</text>\n</svg>\n";
    return o.str();
  }
  double xlo = r.points.front().max_error_mm, xhi = r.points.back().max_error_mm;
  double ylo = 1e300, yhi = double(std::max<std::size_t>(r.rotation_bytes_in, 1));
  for (const SweepPoint& p : r.points) {
    ylo = std::min(ylo, double(std::max<std::size_t>(p.rotation_bytes_out, 1)));
    yhi = std::max(yhi, double(p.rotation_bytes_out));
  }
  const auto [x0, x1] = decades(xlo, xhi);
  const auto [y0, y1] = decades(ylo, yhi);
  Axes a{box, x0, x1, y0, y1};
  a.log_floor = y0;
  a.log_x = true;
  axes_frame(o, a, "error budget --max-error-mm (mm, log)", "rotation bytes (log)", false);
  if (r.rotation_bytes_in > 0) {
    const double Y = a.py(double(r.rotation_bytes_in));
    o << "<line x1='" << num(box.x) << "' y1='" << num(Y) << "' x2='" << num(box.x + box.w)
      << "' y2='" << num(Y) << "' stroke='#888' stroke-dasharray='6 4'/>"
      << "<text x='" << num(box.x + box.w - 4) << "' y='" << num(Y - 5) << "' font-size='11' "
      << "text-anchor='end' fill='#555'>source: " << esc(bytes_text(r.rotation_bytes_in))
      << "</text>\n";
  }
  curve(o, r, a);
  o << "<text x='90' y='" << num(box.y + box.h + 50) << "' font-size='11' fill='#555'>"
    << "each point: rotclean clean --max-error-mm E, rotation bytes as the report counts them"
    << " (red: the final check found nodes over the budget)</text>\n";
  o << "</svg>\n";
  return o.str();
}

}  // namespace rotclean
