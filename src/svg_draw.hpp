// Drawing helpers shared by the SVG pictures (diff_svg.cpp, sweep_svg.cpp): text escaping and
// number formatting, and plot axes (linear or logarithmic on either axis) with a frame, grid
// lines, tick labels and axis titles. Plain SVG 1.1 that browsers render as is.
#pragma once
#include <sstream>
#include <string>
#include <vector>

namespace rotclean::svg {

std::string esc(const std::string& s);                     // XML text / attribute escaping
std::string shorten(const std::string& s, std::size_t n);  // at most n characters, "~" cut
std::string num(double v, int decimals = 1);               // fixed decimals
std::string general(double v);                             // %.4g

// The XML declaration, the <svg> element (width x height, same viewBox, the font) and a white
// background: how every picture rotclean draws begins.
void svg_open(std::ostringstream& o, double width, double height);
// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `count` ticks over `range`.
double nice_step(double range, int count);

struct Box {
  double x, y, w, h;  // pixels
};

// Maps data (x in [x0, x1], y in [y0, y1]) into a box, y up. With log_floor > 0 the y axis is
// logarithmic: y0, y1 are powers of ten, values below log_floor sit on the floor. With log_x the
// x axis is logarithmic from x0 > 0 to x1 (values below x0 sit on x0).
struct Axes {
  Box box;
  double x0, x1, y0, y1;
  double log_floor = 0.0;
  bool log_x = false;
  double px(double x) const;
  double py(double y) const;
};

// Ticks of a logarithmic axis from lo to hi: 1, 2 and 5 times powers of ten when the range is
// at most two decades, else the powers of ten.
std::vector<double> log_ticks(double lo, double hi);

// The frame, grid and labels of `a`; y_from_zero starts linear y ticks at 0.
void axes_frame(std::ostringstream& o, const Axes& a, const std::string& xlabel,
                const std::string& ylabel, bool y_from_zero);

}  // namespace rotclean::svg
