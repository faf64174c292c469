// The clean report as JSON (names are a stable interface: scripts read them; README documents
// them) and as a short aligned text table for people.
#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rotclean/clean.hpp"

namespace rotclean {

namespace {

double ratio(std::size_t out, std::size_t in) {
  return in == 0 ? 0.0 : static_cast<double>(out) / static_cast<double>(in);
}

nlohmann::json channel_json(const ChannelReport& c) {
  return {{"channel", c.channel},
          {"node", c.node},
          {"node_name", c.node_name},
          {"joint", c.is_joint},
          {"pointer", c.pointer},
          {"interpolation_in", to_string(c.interpolation_in)},
          {"interpolation_out", to_string(c.interpolation_out)},
          {"keys_in", c.keys_in},
          {"keys_out", c.keys_out},
          {"flips_fixed", c.flips_fixed},
          {"normalized", c.normalized},
          {"max_angle_deg", c.max_angle_deg},
          {"max_object_mm", c.max_object_mm},
          {"encoding_in", to_string(c.encoding_in)},
          {"encoding_out", to_string(c.encoding_out)},
          {"meshopt_bits", c.meshopt_bits},
          {"constant", c.constant},
          {"dropped", c.dropped},
          {"tolerance_deg", c.tolerance_deg},
          {"bytes_in", c.bytes_in},
          {"bytes_out", c.bytes_out},
          {"ratio", ratio(c.bytes_out, c.bytes_in)}};
}

std::string format(const char* fmt, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, value);
  return buf;
}

std::string pad(std::string s, std::size_t width, bool right = false) {
  if (s.size() >= width) return s;
  return right ? std::string(width - s.size(), ' ') + s : s + std::string(width - s.size(), ' ');
}

std::string node_label(const ChannelReport& c) {
  std::string name = c.node_name;
  if (name.size() > 24) name = name.substr(0, 23) + "~";
  std::string s = std::to_string(c.node);
  if (!name.empty()) s += " " + name;
  if (c.is_joint) s += " *";
  return s;
}

std::string interp_label(const ChannelReport& c) {
  if (c.interpolation_in == c.interpolation_out) return to_string(c.interpolation_in);
  return std::string(to_string(c.interpolation_in)) + ">" + to_string(c.interpolation_out);
}

nlohmann::json joint_errors(const CleanOptions& o) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, mm] : o.joint_error_mm) j[name] = mm;
  return j;
}

std::string storage_label(const ChannelReport& c) {
  if (c.dropped) return "dropped";
  std::string s = to_string(c.encoding_out);
  if (c.meshopt_bits > 0) s = "q" + std::to_string(c.meshopt_bits);
  if (c.constant) s += " const";
  return s;
}

constexpr std::size_t kMaxRows = 10;

// Worst first when the table would be long; otherwise source order reads best.
std::vector<const ChannelReport*> table_order(const AnimationReport& a) {
  std::vector<const ChannelReport*> rows;
  for (const ChannelReport& c : a.channels) rows.push_back(&c);
  if (rows.size() > kMaxRows)
    std::stable_sort(rows.begin(), rows.end(), [](const ChannelReport* x, const ChannelReport* y) {
      if (x->max_object_mm != y->max_object_mm) return x->max_object_mm > y->max_object_mm;
      return x->max_angle_deg > y->max_angle_deg;
    });
  return rows;
}

std::vector<std::string> table_row(const ChannelReport& c) {
  return {std::to_string(c.channel) + (c.pointer ? " ptr" : ""),
          node_label(c),
          interp_label(c),
          std::to_string(c.keys_in),
          std::to_string(c.keys_out),
          storage_label(c),
          std::to_string(c.flips_fixed),
          std::to_string(c.normalized),
          std::to_string(c.bytes_in) + ">" + std::to_string(c.bytes_out),
          format("%.5f", c.max_angle_deg),
          format("%.4f", c.max_object_mm)};
}

// The cells in aligned columns, one line per row.
std::string aligned(const std::vector<std::vector<std::string>>& cells) {
  std::vector<std::size_t> width(cells.front().size(), 0);
  for (const auto& row : cells)
    for (std::size_t k = 0; k < row.size(); ++k) width[k] = std::max(width[k], row[k].size());
  std::string s;
  for (const auto& row : cells) {
    std::string line = " ";
    for (std::size_t k = 0; k < row.size(); ++k) {
      const bool numeric = k != 1 && k != 2 && k != 5;  // names and labels left-aligned
      line += ' ';
      line += pad(row[k], width[k], numeric);
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    s += line + "\n";
  }
  return s;
}

// The animation's line and the table of its channels.
std::string animation_table(const AnimationReport& a) {
  std::string s = "animation " + std::to_string(a.index);
  if (!a.name.empty()) s += " \"" + a.name + "\"";
  s += ": " + format("%.3f", a.duration) + " s, " + std::to_string(a.channels.size()) +
       " rotation channel" + (a.channels.size() == 1 ? "" : "s") + "\n";
  if (a.channels.empty()) return s;

  const std::vector<const ChannelReport*> rows = table_order(a);
  const std::size_t shown = std::min(rows.size(), kMaxRows);
  std::vector<std::vector<std::string>> cells;
  cells.push_back({"channel", "node", "interp", "keys in", "out", "stored", "flips", "norm",
                   "bytes", "max deg", "max mm"});
  for (std::size_t i = 0; i < shown; ++i) cells.push_back(table_row(*rows[i]));
  s += aligned(cells);
  if (rows.size() > shown)
    s += "  ... " + std::to_string(rows.size() - shown) + " more (see --report)\n";
  if (std::any_of(a.channels.begin(), a.channels.end(),
                  [](const ChannelReport& c) { return c.pointer; }))
    s += "  ptr: the channel animates the rotation through KHR_animation_pointer\n";
  return s;
}

std::string totals_line(const CleanReport& r) {
  const Totals& t = r.totals;
  return "total: " + std::to_string(t.animations) + " animation" + (t.animations == 1 ? "" : "s") +
         ", " + std::to_string(t.channels) + " rotation channel" + (t.channels == 1 ? "" : "s") +
         ", keys " + std::to_string(t.keys_in) + " -> " + std::to_string(t.keys_out) + ", " +
         std::to_string(t.flips_fixed) + " flips fixed, " + std::to_string(t.normalized) +
         " normalized, " + (t.errors_bounded ? "at most " : "max ") +
         format("%.5f", t.max_angle_deg) + " deg, " + format("%.4f", t.max_object_mm) +
         " mm; rotation data " + std::to_string(t.rotation_bytes_in) + " -> " +
         std::to_string(t.rotation_bytes_out) + " bytes" +
         (r.options.write.meshopt ? " before meshopt compression" : "") +
         (t.rotation_bytes_in > 0
              ? " (" + format("%.1f", 100.0 * ratio(t.rotation_bytes_out, t.rotation_bytes_in)) +
                    " %)"
              : std::string()) +
         "\n";
}

}  // namespace

std::string report_json(const CleanReport& r) {
  nlohmann::json j;
  j["input"] = r.input;
  j["output"] = r.output;
  j["seconds"] = r.seconds;
  j["options"] = {{"rate_hz", r.options.rate_hz ? nlohmann::json(*r.options.rate_hz)
                                                : nlohmann::json("source")},
                  {"interp", to_string(r.options.interp)},
                  {"strict", r.options.strict},
                  {"shell_mm", r.options.shell_mm},
                  {"max_error_mm", r.options.max_error_mm},
                  {"joint_error_mm", joint_errors(r.options)},
                  {"player", to_string(r.options.player)},
                  {"quantize", to_string(r.options.quantize)},
                  {"reduce", r.options.reduce},
                  {"drop_rest", r.options.drop_rest},
                  {"shared_times", r.options.shared_times},
                  {"meshopt", r.options.write.meshopt}};
  j["warnings"] = r.warnings;
  j["repairs"] = {{"strided_accessors", r.repairs.strided_accessors},
                  {"min_max_fixed", r.repairs.min_max_fixed},
                  {"duplicate_times", r.repairs.duplicate_times}};
  nlohmann::json anims = nlohmann::json::array();
  for (const AnimationReport& a : r.animations) {
    nlohmann::json channels = nlohmann::json::array();
    for (const ChannelReport& c : a.channels) channels.push_back(channel_json(c));
    anims.push_back({{"index", a.index},
                     {"name", a.name},
                     {"duration", a.duration},
                     {"rotation_bytes_in", a.rotation_bytes_in},
                     {"rotation_bytes_out", a.rotation_bytes_out},
                     {"ratio", ratio(a.rotation_bytes_out, a.rotation_bytes_in)},
                     {"budget_scale", a.budget_scale},
                     {"budget_evaluations", a.budget_evaluations},
                     {"nodes_over_budget", a.nodes_over_budget},
                     {"errors_bounded", a.errors_bounded},
                     {"channels", channels}});
  }
  j["animations"] = anims;
  const Totals& t = r.totals;
  j["totals"] = {{"animations", t.animations},
                 {"channels", t.channels},
                 {"keys_in", t.keys_in},
                 {"keys_out", t.keys_out},
                 {"flips_fixed", t.flips_fixed},
                 {"normalized", t.normalized},
                 {"max_angle_deg", t.max_angle_deg},
                 {"max_object_mm", t.max_object_mm},
                 {"rotation_bytes_in", t.rotation_bytes_in},
                 {"rotation_bytes_out", t.rotation_bytes_out},
                 {"ratio", ratio(t.rotation_bytes_out, t.rotation_bytes_in)},
                 {"nodes_over_budget", t.nodes_over_budget},
                 {"errors_bounded", t.errors_bounded}};
  return j.dump(2) + "\n";
}

std::string report_table(const CleanReport& r) {
  std::string s = r.input;
  if (!r.output.empty()) s += " -> " + r.output;
  s += "  (" + format("%.2f", r.seconds) + " s)\n";
  for (const AnimationReport& a : r.animations) s += animation_table(a);
  s += totals_line(r);
  const Totals& t = r.totals;
  if (compresses(r.options))
    s += "budget: " + format("%g", r.options.max_error_mm) + " mm for the " +
         to_string(r.options.player) + " player" +
         (t.nodes_over_budget > 0 ? ", " + std::to_string(t.nodes_over_budget) + " node(s) OVER it"
                                  : std::string(", held")) +
         "\n";
  if (!r.animations.empty() && t.channels > 0)
    s += "(* = skin joint; errors vs. the source as a glTF player plays it, shell " +
         format("%g", r.options.shell_mm) + " mm)\n";
  if (t.errors_bounded)
    s += "(\"at most\": the keys written are the source's but for signs and float rounding; the "
         "errors are a proven bound of what three.js's decoding moves, not sampled)\n";
  return s;
}

}  // namespace rotclean
