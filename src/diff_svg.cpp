// SVG rendering of a diff (see diff_svg.hpp). Layout, 1200 x ~1000 px: a title and legend on
// top; on the left one error-over-time panel per worst joint; on the right the worst joint's
// virtual vertex path and the per-comparison totals. Long series are thinned to a min / max pair
// per pixel column, so peaks survive and the file stays small.
#include "rotclean/diff_svg.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "diff_rank.hpp"
#include "svg_draw.hpp"

namespace rotclean {

namespace {
using namespace svg;  // esc, num, general, Box, Axes, axes_frame, ...

const char* mode_color(const std::string& mode) {
  if (mode == "slerp") return "#1f77b4";
  if (mode == "nlerp") return "#ff7f0e";
  if (mode == "step") return "#2ca02c";
  if (mode == "squad") return "#9467bd";
  return "#d62728";  // file B
}
constexpr const char* kReferenceColor = "#b0b0b0";

// Dashes let a line show through another drawn over it (nlerp often sits on slerp).
const char* mode_dash(const std::string& mode) {
  if (mode == "nlerp") return " stroke-dasharray='6 3'";
  if (mode == "squad") return " stroke-dasharray='2 2'";
  return "";
}

// A polyline of (x, y) data, thinned to a min / max pair per two-pixel column.
void series_line(std::ostringstream& o, const Axes& a, const std::vector<float>& xs,
                 const std::vector<float>& ys, const char* color, const char* dash, double width) {
  const std::size_t n = std::min(xs.size(), ys.size());
  if (n == 0) return;
  o << "<polyline fill='none' stroke='" << color << "' stroke-width='" << num(width) << "'" << dash
    << " stroke-linejoin='round' points='";
  std::size_t i = 0;
  while (i < n) {
    const int col = int(std::floor(a.px(xs[i]) / 2.0));
    std::size_t j = i, lo = i, hi = i;
    while (j < n && int(std::floor(a.px(xs[j]) / 2.0)) == col) {
      if (ys[j] < ys[lo]) lo = j;
      if (ys[j] > ys[hi]) hi = j;
      ++j;
    }
    const std::size_t first = std::min(lo, hi), second = std::max(lo, hi);
    o << num(a.px(xs[first])) << ',' << num(a.py(ys[first])) << ' ';
    if (second != first) o << num(a.px(xs[second])) << ',' << num(a.py(ys[second])) << ' ';
    i = j;
  }
  o << "'/>\n";
}

using detail::rank_joints;
using Ranked = detail::RankedJoint;

std::string anim_label(const AnimationDiff& a) {
  return a.name.empty() ? "animation #" + std::to_string(a.index) : a.name;
}

void error_panel(std::ostringstream& o, const DiffResult& r, const Ranked& row, int rank,
                 const Box& box) {
  const AnimationDiff& ad = r.animations[row.animation];
  double ymax = 0.0, ymin_nonzero = 0.0;
  for (const ModeDiff& md : ad.modes) {
    const double m = md.channels[row.channel].max_object_mm;
    ymax = std::max(ymax, m);
    if (m > 0.0 && (ymin_nonzero == 0.0 || m < ymin_nonzero)) ymin_nonzero = m;
  }
  Axes a{box, double(ad.start), double(ad.end > ad.start ? ad.end : ad.start + 1.0f), 0.0, 1.0};
  // When one mode's error dwarfs another's (step next to nlerp, say), a linear axis would draw
  // the small one as a flat line on zero: use a log axis from a decade below the smallest peak.
  const bool log_axis = ymin_nonzero > 0.0 && ymax / ymin_nonzero > 10.0;
  if (log_axis) {
    a.y0 = std::pow(10.0, std::floor(std::log10(ymin_nonzero)) - 1.0);
    a.y1 = std::pow(10.0, std::ceil(std::log10(ymax * 1.05)));
    a.log_floor = a.y0;
  } else {
    const double step = nice_step(ymax > 0 ? ymax : 1.0, 4);
    a.y1 = ymax > 0 ? std::ceil(ymax * 1.05 / step) * step : 1.0;
  }
  const ChannelDiff& worst = ad.modes[row.mode].channels[row.channel];
  o << "<text x='" << num(box.x) << "' y='" << num(box.y - 6) << "' font-size='13'>"
    << "<tspan font-weight='bold'>" << rank << ". " << esc(shorten(worst.node_name, 32))
    << "</tspan>"
    << "<tspan fill='#555'> (" << esc(shorten(anim_label(ad), 20)) << "): max " << num(row.mm, 2)
    << " mm, " << num(row.deg, 2) << "\u00b0</tspan></text>\n";
  axes_frame(o, a, "time (s)", log_axis ? "error (mm, log)" : "error (mm)", true);
  for (const ModeDiff& md : ad.modes)
    series_line(o, a, md.times, md.channels[row.channel].object_mm, mode_color(md.mode),
                mode_dash(md.mode), 1.5);
}

// The plane of largest motion of a path (in millimetres), and the projection onto it.
struct MotionPlane {
  Eigen::Vector3d mean, e1, e2;
  std::pair<double, double> project(const glm::dvec3& v) const {
    const Eigen::Vector3d q = Eigen::Vector3d(v.x, v.y, v.z) * 1e3 - mean;
    return std::pair<double, double>(q.dot(e1), q.dot(e2));
  }
};

// nullopt when the path has no points.
std::optional<MotionPlane> motion_plane(const VertexPath& p) {
  // Points in millimetres; the plane of largest motion from the covariance of all of them.
  std::vector<Eigen::Vector3d> pts;
  for (const auto& v : p.reference) pts.emplace_back(v.x * 1e3, v.y * 1e3, v.z * 1e3);
  for (const auto& m : p.modes)
    for (const auto& v : m) pts.emplace_back(v.x * 1e3, v.y * 1e3, v.z * 1e3);
  if (pts.empty()) return std::nullopt;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& q : pts) mean += q;
  mean /= double(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& q : pts) cov += (q - mean) * (q - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  // Eigenvalues come in increasing order: the last two columns span the plane.
  return MotionPlane{mean, eig.eigenvectors().col(2), eig.eigenvectors().col(1)};
}

using PlanePoints = std::vector<std::pair<double, double>>;

// The extent of the projected points, the origin included.
struct Bounds {
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  void add(double x, double y) {
    xmin = std::min(xmin, x), xmax = std::max(xmax, x);
    ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  }
  double extent() const { return std::max({xmax - xmin, ymax - ymin, 1e-6}); }
};

// Differences far below the path's size would vanish under its line: magnify them (by a round
// factor, said on the picture) to about 4% of the extent.
double magnification(const VertexPath& p, double extent) {
  double dev = 0.0;
  for (const auto& m : p.modes)
    for (std::size_t i = 0; i < m.size() && i < p.reference.size(); ++i)
      dev = std::max(dev, glm::length(m[i] - p.reference[i]) * 1e3);
  double gain = 1.0;
  if (dev > 0.0 && dev < 0.04 * extent) {
    const double want = 0.04 * extent / dev;
    const double p10 = std::pow(10.0, std::floor(std::log10(want)));
    gain = want >= 5 * p10 ? 5 * p10 : want >= 2 * p10 ? 2 * p10 : p10;
  }
  return gain;
}

// Each comparison's projected path, its differences from `ref` magnified by `gain`.
std::vector<PlanePoints> magnified_modes(const VertexPath& p, const MotionPlane& plane,
                                         const PlanePoints& ref, double gain, Bounds& bounds) {
  std::vector<PlanePoints> modes;
  for (const auto& m : p.modes) {
    modes.emplace_back();
    for (std::size_t i = 0; i < m.size() && i < ref.size(); ++i) {
      const auto q = plane.project(m[i]);
      const double x = ref[i].first + gain * (q.first - ref[i].first);
      const double y = ref[i].second + gain * (q.second - ref[i].second);
      modes.back().emplace_back(x, y);
      bounds.add(x, y);
    }
  }
  return modes;
}

// Equal scale on both axes, centred, with a margin.
Axes square_axes(const Box& box, const Bounds& b) {
  const double extent = b.extent() * 1.1;
  const double cx = (b.xmin + b.xmax) / 2, cy = (b.ymin + b.ymax) / 2;
  const double aspect = box.h / box.w;
  Axes a{box, cx - extent / 2, cx + extent / 2, cy - extent * aspect / 2, cy + extent * aspect / 2};
  if (aspect < 1.0)
    a = Axes{box, cx - extent / aspect / 2, cx + extent / aspect / 2, cy - extent / 2,
             cy + extent / 2};
  return a;
}

void path_caption(std::ostringstream& o, const DiffResult& r, const Box& box, double gain) {
  const VertexPath& p = *r.path;
  const AnimationDiff& ad = r.animations[std::size_t(p.animation)];
  o << "<text x='" << num(box.x) << "' y='" << num(box.y - 24) << "' font-size='13'>"
    << "<tspan font-weight='bold'>Virtual vertex path of " << esc(shorten(p.node_name, 28))
    << "</tspan><tspan fill='#555'> (" << esc(shorten(anim_label(ad), 16)) << ")</tspan></text>\n";
  o << "<text x='" << num(box.x) << "' y='" << num(box.y - 8) << "' font-size='11' fill='#555'>"
    << "t = " << general(p.times.empty() ? 0.0 : p.times.front()) << " to "
    << general(p.times.empty() ? 0.0 : p.times.back())
    << " s, projected on its plane of largest motion"
    << (gain > 1.0 ? "; differences from the reference \u00d7" + general(gain) : std::string())
    << "</text>\n";
}

void path_line(std::ostringstream& o, const Axes& a, const PlanePoints& pts, const char* color,
               double width, const char* extra) {
  if (pts.empty()) return;
  o << "<polyline fill='none' stroke='" << color << "' stroke-width='" << num(width) << "' "
    << extra << " stroke-linejoin='round' points='";
  double lx = 1e300, ly = 1e300;
  for (const auto& [x, y] : pts) {
    const double X = a.px(x), Y = a.py(y);
    if (std::fabs(X - lx) + std::fabs(Y - ly) < 1.5) continue;  // steps too small to see
    o << num(X) << ',' << num(Y) << ' ';
    lx = X, ly = Y;
  }
  o << "'/>\n";
}

// Marks where the path starts; the label goes on the side with room.
void start_marker(std::ostringstream& o, const Axes& a, const Box& box,
                  const std::pair<double, double>& start, const VertexPath& p) {
  const double X = a.px(start.first), Y = a.py(start.second);
  const bool right = X < box.x + box.w - 70;
  o << "<circle cx='" << num(X) << "' cy='" << num(Y) << "' r='4' fill='none' stroke='#333'/>"
    << "<text x='" << num(right ? X + 7 : X - 7) << "' y='" << num(Y + 4) << "' font-size='11' "
    << "fill='#333' text-anchor='" << (right ? "start" : "end")
    << "'>t = " << general(p.times.empty() ? 0.0 : p.times.front()) << " s</text>\n";
}

void path_panel(std::ostringstream& o, const DiffResult& r, const Box& box) {
  const VertexPath& p = *r.path;
  const std::optional<MotionPlane> plane = motion_plane(p);
  if (!plane) return;
  PlanePoints ref;
  for (const auto& v : p.reference) ref.push_back(plane->project(v));
  Bounds bounds;
  for (const auto& [x, y] : ref) bounds.add(x, y);
  const double gain = magnification(p, bounds.extent());
  const std::vector<PlanePoints> modes = magnified_modes(p, *plane, ref, gain, bounds);
  const Axes a = square_axes(box, bounds);
  path_caption(o, r, box, gain);
  axes_frame(o, a, "principal axis 1 (mm)", "principal axis 2 (mm)", false);
  path_line(o, a, ref, kReferenceColor, 5.0, "stroke-linecap='round'");
  for (std::size_t m = 0; m < modes.size(); ++m)
    path_line(o, a, modes[m], mode_color(r.modes[m]), 1.5, mode_dash(r.modes[m]));
  if (!ref.empty()) start_marker(o, a, box, ref[0], p);
}

// Layout of the picture, in pixels.
constexpr double kWidth = 1200, kTop = 96, kPanelH = 110, kPanelGap = 50;

void svg_title(std::ostringstream& o, const DiffResult& r) {
  std::string title = "rotclean diff: " + r.file_a;
  if (r.two_files) title += "  vs  " + r.file_b;
  o << "<text x='20' y='28' font-size='18' font-weight='bold'>" << esc(title) << "</text>\n";
  std::string sub = "object-space error of each joint's virtual vertices at " +
                    general(r.shell_mm) + " mm, against the file as a glTF player plays it; ";
  sub += r.two_files ? std::string("B played as glTF plays it")
         : r.rate_hz ? "each mode resampled at " + general(*r.rate_hz) + " Hz"
                     : std::string("each mode plays the same keys");
  o << "<text x='20' y='48' font-size='12' fill='#444'>" << esc(sub) << "</text>\n";
}

// One legend entry at x = lx, which moves on past it.
void legend_entry(std::ostringstream& o, double& lx, const std::string& label, const char* color,
                  const char* dash, double w) {
  const double ly = 72;
  o << "<line x1='" << num(lx) << "' y1='" << num(ly) << "' x2='" << num(lx + 28) << "' y2='"
    << num(ly) << "' stroke='" << color << "' stroke-width='" << num(w) << "'" << dash << "/>"
    << "<text x='" << num(lx + 34) << "' y='" << num(ly + 4) << "' font-size='12'>" << esc(label)
    << "</text>\n";
  lx += 44 + 7.5 * double(label.size());
}

void legend(std::ostringstream& o, const DiffResult& r) {
  double lx = 20;
  for (const std::string& m : r.modes)
    legend_entry(o, lx, r.two_files ? "B" : m, mode_color(m), mode_dash(m), 2.5);
  legend_entry(o, lx, "reference (path)", kReferenceColor, "", 5);
}

// Error over time, the k worst joints first.
void error_panels(std::ostringstream& o, const DiffResult& r, const std::vector<Ranked>& rows,
                  std::size_t k) {
  for (std::size_t i = 0; i < k; ++i)
    error_panel(o, r, rows[i], int(i + 1),
                Box{82, kTop + 20 + double(i) * (kPanelH + kPanelGap), 560, kPanelH});
  if (rows.empty())
    o << "<text x='70' y='" << num(kTop + 40) << "' font-size='13'>no rotation channels</text>\n";
  if (rows.size() > k)
    o << "<text x='82' y='" << num(kTop + double(k) * (kPanelH + kPanelGap) + 8)
      << "' font-size='11' fill='#555'>" << rows.size() - k
      << " more joints below these; see the table or --csv</text>\n";
}

// The per-comparison totals, below the path panel `pbox`.
void totals_table(std::ostringstream& o, const DiffResult& r, const Box& pbox) {
  double ty = pbox.y + pbox.h + 50;
  o << "<text x='" << num(pbox.x - 40) << "' y='" << num(ty) << "' font-size='12' "
    << "font-weight='bold'>" << (r.two_files ? "" : "mode") << "<tspan x='" << num(pbox.x + 60)
    << "'>max angle</tspan><tspan x='" << num(pbox.x + 160) << "'>max error</tspan><tspan x='"
    << num(pbox.x + 260) << "'>worst joint</tspan></text>\n";
  for (std::size_t m = 0; m < r.totals.size(); ++m) {
    ty += 22;
    const DiffTotals& t = r.totals[m];
    const std::string worst =
        t.worst_animation >= 0 && t.max_object_mm > 0.0 ? t.worst_node_name : std::string("-");
    o << "<text x='" << num(pbox.x - 40) << "' y='" << num(ty) << "' font-size='12'>"
      << "<tspan fill='" << mode_color(t.mode) << "' font-weight='bold'>"
      << esc(r.two_files ? "B vs A" : t.mode) << "</tspan><tspan x='" << num(pbox.x + 60) << "'>"
      << num(t.max_angle_deg, 3) << "\u00b0</tspan><tspan x='" << num(pbox.x + 160) << "'>"
      << num(t.max_object_mm, 3) << " mm</tspan><tspan x='" << num(pbox.x + 260) << "'>"
      << esc(shorten(worst, 26)) << "</tspan></text>\n";
  }
}

}  // namespace

std::string diff_svg(const DiffResult& r, const SvgOptions& options) {
  const std::vector<Ranked> rows = rank_joints(r);
  const std::size_t k = std::min(rows.size(), std::size_t(std::max(options.joints, 1)));
  const double left_h = double(std::max<std::size_t>(k, 1)) * (kPanelH + kPanelGap);
  const double right_h = 470 + 40 + 22.0 * double(r.modes.size() + 1);
  const double height = kTop + std::max(left_h, right_h) + 10;

  std::ostringstream o;
  svg_open(o, kWidth, height);
  svg_title(o, r);
  legend(o, r);
  error_panels(o, r, rows, k);
  // The worst joint's path and the totals.
  const Box pbox{730, kTop + 44, 440, 440};
  if (r.path) path_panel(o, r, pbox);
  totals_table(o, r, pbox);
  o << "</svg>\n";
  return o.str();
}

}  // namespace rotclean
