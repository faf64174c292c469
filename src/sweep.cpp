// The sweep of sweep.hpp: one clean_document per budget on a copy of the document, and the
// curve as JSON and as a table (the picture is in sweep_svg.cpp).
#include "rotclean/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>

#include "rotclean/error.hpp"

namespace rotclean {
namespace {

// The storage label of the report's table: encoding, or the meshopt filter's bits.
std::string storage(const ChannelReport& c) {
  if (c.meshopt_bits == 0) return to_string(c.encoding_out);
  std::string label = "q";  // appended: GCC 12 warns falsely on "q" + std::string
  label += std::to_string(c.meshopt_bits);
  return label;
}

SweepPoint point_of(const CleanReport& report, double budget_mm, double seconds) {
  SweepPoint p;
  p.max_error_mm = budget_mm;
  p.rotation_bytes_out = report.totals.rotation_bytes_out;
  p.keys_out = report.totals.keys_out;
  p.max_object_mm = report.totals.max_object_mm;
  p.nodes_over_budget = report.totals.nodes_over_budget;
  p.seconds = seconds;
  for (const AnimationReport& a : report.animations)
    for (const ChannelReport& c : a.channels) {
      if (c.dropped) {
        ++p.dropped;
        continue;
      }
      ++p.encodings[storage(c)];
      if (c.constant) ++p.constant;
    }
  return p;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// "16: 12, 8: 3, float: 1" (by name), then the dropped channels.
std::string encodings_text(const SweepPoint& p) {
  std::string s;
  for (const auto& [name, n] : p.encodings) {
    if (!s.empty()) s += ", ";
    s += name + ": " + std::to_string(n);
  }
  if (p.dropped)
    s += (s.empty() ? "" : ", ") + std::string("dropped: ") + std::to_string(p.dropped);
  return s.empty() ? "-" : s;
}

}  // namespace

std::vector<double> default_sweep_errors() { return {0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5}; }

SweepResult sweep(const Document& doc, const CleanOptions& options,
                  std::span<const double> errors_mm) {
  std::vector<double> budgets(errors_mm.begin(), errors_mm.end());
  if (budgets.empty()) throw UsageError("sweep needs at least one error budget");
  for (double e : budgets)
    if (!(std::isfinite(e) && e > 0.0))
      throw UsageError("every sweep budget must be a positive number of millimetres");
  std::sort(budgets.begin(), budgets.end());
  budgets.erase(std::unique(budgets.begin(), budgets.end()), budgets.end());

  SweepResult result;
  result.input = doc.path.string();
  result.options = options;
  std::set<std::string> seen;
  for (double budget : budgets) {
    CleanOptions at = options;
    at.max_error_mm = budget;
    Document copy = doc;
    const auto start = std::chrono::steady_clock::now();
    const CleanReport report = clean_document(copy, at);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.points.push_back(point_of(report, budget, seconds));
    result.channels = report.totals.channels;
    result.rotation_bytes_in = report.totals.rotation_bytes_in;
    result.keys_in = report.totals.keys_in;
    for (const std::string& w : report.warnings)
      if (seen.insert(w).second) result.warnings.push_back(w);
  }
  return result;
}

std::string sweep_json(const SweepResult& r) {
  nlohmann::json j;
  j["input"] = r.input;
  // The options as `clean --report` spells them (one list of names), less the budget.
  CleanReport echo;
  echo.options = r.options;
  j["options"] = nlohmann::json::parse(report_json(echo))["options"];
  j["options"].erase("max_error_mm");
  j["channels"] = r.channels;
  j["rotation_bytes_in"] = r.rotation_bytes_in;
  j["keys_in"] = r.keys_in;
  j["warnings"] = r.warnings;
  nlohmann::json points = nlohmann::json::array();
  for (const SweepPoint& p : r.points)
    points.push_back(
        {{"max_error_mm", p.max_error_mm},
         {"rotation_bytes_out", p.rotation_bytes_out},
         {"ratio", r.rotation_bytes_in ? double(p.rotation_bytes_out) / r.rotation_bytes_in : 0.0},
         {"keys_out", p.keys_out},
         {"encodings", p.encodings},
         {"constant", p.constant},
         {"dropped", p.dropped},
         {"max_object_mm", p.max_object_mm},
         {"nodes_over_budget", p.nodes_over_budget},
         {"seconds", p.seconds}});
  j["points"] = points;
  return j.dump(2) + "\n";
}

std::string sweep_table(const SweepResult& r) {
  std::string s = r.input + ": " + std::to_string(r.channels) + " rotation channel" +
                  (r.channels == 1 ? "" : "s") + ", " + std::to_string(r.keys_in) + " keys, " +
                  std::to_string(r.rotation_bytes_in) + " B of rotation data\n";
  std::vector<std::vector<std::string>> cells = {
      {"budget mm", "rot bytes", "ratio", "keys", "stored (channels)", "max mm", "over", "s"}};
  for (const SweepPoint& p : r.points)
    cells.push_back(
        {fixed(p.max_error_mm, 3), std::to_string(p.rotation_bytes_out),
         r.rotation_bytes_in ? fixed(double(p.rotation_bytes_out) / r.rotation_bytes_in, 3) : "-",
         std::to_string(p.keys_out), encodings_text(p), fixed(p.max_object_mm, 4),
         std::to_string(p.nodes_over_budget), fixed(p.seconds, 2)});
  std::vector<std::size_t> width(cells[0].size(), 0);
  for (const auto& row : cells)
    for (std::size_t k = 0; k < row.size(); ++k) width[k] = std::max(width[k], row[k].size());
  for (const auto& row : cells) {
    std::string line;
    for (std::size_t k = 0; k < row.size(); ++k) {
      const std::string pad(width[k] - row[k].size(), ' ');
      line += k == 4 ? "  " + row[k] + pad : "  " + pad + row[k];  // text left, numbers right
    }
    s += line + "\n";
  }
  return s;
}

}  // namespace rotclean
