// Reports of `rotclean diff`: JSON (stable names, see diff.hpp), CSV time series, text table.
#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "diff_rank.hpp"
#include "rotclean/diff.hpp"

namespace rotclean {

namespace {

using nlohmann::ordered_json;

std::string anim_label(const AnimationDiff& a) {
  if (!a.name.empty()) return a.name;
  std::string label = "#";  // appended: see diff.cpp's node_label
  label += std::to_string(a.index);
  return label;
}

ordered_json worst_json(const DiffResult& r, int animation, int node, const std::string& name,
                        float time) {
  if (animation < 0 || node < 0) return nullptr;
  const AnimationDiff& a = r.animations[std::size_t(animation)];
  ordered_json j;
  j["animation"] = a.index;
  j["animation_name"] = a.name;
  j["node"] = node;
  j["node_name"] = name;
  j["time"] = time;
  return j;
}

ordered_json channel_json(const ChannelDiff& c) {
  ordered_json j;
  j["channel"] = c.channel;
  j["node"] = c.node;
  j["node_name"] = c.node_name;
  j["is_joint"] = c.is_joint;
  j["pointer"] = c.pointer;
  j["interpolation"] = to_string(c.interpolation_ref);
  j["interpolation_candidate"] = to_string(c.interpolation_cand);
  j["keys"] = c.keys_ref;
  j["keys_candidate"] = c.keys_cand;
  j["max_angle_deg"] = c.max_angle_deg;
  j["mean_angle_deg"] = c.mean_angle_deg;
  j["max_object_mm"] = c.max_object_mm;
  j["worst_time"] = c.worst_time;
  return j;
}

ordered_json mode_json(const DiffResult& r, std::size_t a, std::size_t m) {
  const ModeDiff& md = r.animations[a].modes[m];
  ordered_json j;
  j["max_angle_deg"] = md.max_angle_deg;
  j["max_object_mm"] = md.max_object_mm;
  j["worst"] = worst_json(r, int(a), md.worst_node, md.worst_node_name, md.worst_time);
  j["channels"] = ordered_json::array();
  for (const ChannelDiff& c : md.channels) j["channels"].push_back(channel_json(c));
  return j;
}

ordered_json totals_json(const DiffResult& r, std::size_t m) {
  const DiffTotals& t = r.totals[m];
  ordered_json j;
  j["max_angle_deg"] = t.max_angle_deg;
  j["max_object_mm"] = t.max_object_mm;
  j["mean_angle_deg"] = t.mean_angle_deg;
  j["worst"] = worst_json(r, t.worst_animation, t.worst_node, t.worst_node_name, t.worst_time);
  return j;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

std::string fixed(double v, int decimals = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string general(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string pad(std::string s, std::size_t width, bool right = false) {
  if (s.size() > width) s = s.substr(0, width - 1) + "~";
  const std::string fill(width - s.size(), ' ');
  return right ? fill + s : s + fill;
}

void table_title(std::ostringstream& o, const DiffResult& r) {
  if (r.two_files) {
    o << "rotclean diff: " << r.file_a << " vs " << r.file_b << " (shell " << fixed(r.shell_mm, 0)
      << " mm)\n";
    if (!r.structural.empty()) {
      o << "structural differences:\n";
      for (const std::string& s : r.structural) o << "  " << s << "\n";
    }
  } else {
    o << "rotclean diff: " << r.file_a << " (";
    o << (r.rate_hz ? "resampled at " + general(*r.rate_hz) + " Hz" : std::string("source keys"))
      << ", shell " << fixed(r.shell_mm, 0) << " mm; reference: glTF playback)\n";
  }
}

// Per comparison totals.
void totals_rows(std::ostringstream& o, const DiffResult& r) {
  o << pad(r.two_files ? "" : "mode", 8) << pad("max deg", 10, true) << pad("mean deg", 10, true)
    << pad("max mm", 10, true) << "   worst node (any node, as clean counts)\n";
  for (std::size_t m = 0; m < r.totals.size(); ++m) {
    const DiffTotals& t = r.totals[m];
    o << pad(r.two_files ? "B vs A" : t.mode, 8) << pad(fixed(t.max_angle_deg), 10, true)
      << pad(fixed(t.mean_angle_deg), 10, true) << pad(fixed(t.max_object_mm), 10, true) << "   ";
    if (t.worst_animation < 0 || (t.max_object_mm == 0.0 && t.max_angle_deg == 0.0)) {
      o << "-\n";
      continue;
    }
    const AnimationDiff& a = r.animations[std::size_t(t.worst_animation)];
    o << t.worst_node_name << " in " << anim_label(a) << " at " << fixed(t.worst_time) << " s\n";
  }
}

// The comparison of `a` with the largest mm (then angle); 0 when it has none.
std::size_t worst_mode(const AnimationDiff& a) {
  std::size_t best = 0;
  for (std::size_t m = 1; m < a.modes.size(); ++m)
    if (a.modes[m].max_object_mm > a.modes[best].max_object_mm ||
        (a.modes[m].max_object_mm == a.modes[best].max_object_mm &&
         a.modes[m].max_angle_deg > a.modes[best].max_angle_deg))
      best = m;
  return best;
}

// Per animation (when there are several): the worst joint under the worst comparison.
void per_animation_rows(std::ostringstream& o, const DiffResult& r) {
  std::size_t w = 9;
  for (const AnimationDiff& a : r.animations) w = std::max(w, anim_label(a).size());
  w = std::min<std::size_t>(w, 24);
  o << "\nper animation (worst comparison and its worst joint):\n";
  for (const AnimationDiff& a : r.animations) {
    const std::size_t best = worst_mode(a);
    o << "  " << pad(anim_label(a), w);
    if (a.modes.empty() || a.modes[best].worst_node < 0) {
      o << "  no rotation channels\n";
      continue;
    }
    const ModeDiff& md = a.modes[best];
    o << "  " << pad(r.two_files ? "B" : md.mode, 6) << pad(fixed(md.max_angle_deg), 9, true)
      << " deg" << pad(fixed(md.max_object_mm), 10, true) << " mm   " << md.worst_node_name
      << " at " << fixed(md.worst_time) << " s\n";
  }
}

using detail::rank_joints;
using detail::RankedJoint;

const std::string& row_node_name(const DiffResult& r, const RankedJoint& row) {
  return r.animations[row.animation].modes[0].channels[row.channel].node_name;
}

// Worst joints first, the `shown` first rows of `rows`.
void worst_joints_rows(std::ostringstream& o, const DiffResult& r,
                       const std::vector<RankedJoint>& rows, std::size_t shown) {
  std::size_t anim_w = 9, node_w = 4;
  for (std::size_t i = 0; i < shown; ++i) {
    anim_w = std::max(anim_w, anim_label(r.animations[rows[i].animation]).size());
    node_w = std::max(node_w, row_node_name(r, rows[i]).size());
  }
  anim_w = std::min<std::size_t>(anim_w, 20);
  node_w = std::min<std::size_t>(node_w, 28);
  // One file: deg and mm per mode (times are in the JSON); two files: deg, mm and the time.
  const bool with_time = r.two_files;
  o << "\nworst joints (" << shown << " of " << rows.size() << "; deg = max local angle, mm = max "
    << "object-space error" << (with_time ? ", s = time of the worst mm" : "") << ")\n";
  o << pad("animation", anim_w) << "  " << pad("node", node_w);
  for (const std::string& m : r.modes) {
    o << "  " << pad((r.two_files ? std::string("B") : m) + " deg", 10, true) << pad("mm", 9, true);
    if (with_time) o << pad("s", 8, true);
  }
  o << "\n";
  for (std::size_t i = 0; i < shown; ++i) {
    const AnimationDiff& ad = r.animations[rows[i].animation];
    o << pad(anim_label(ad), anim_w) << "  " << pad(row_node_name(r, rows[i]), node_w);
    for (const ModeDiff& md : ad.modes) {
      const ChannelDiff& c = md.channels[rows[i].channel];
      o << "  " << pad(fixed(c.max_angle_deg), 10, true) << pad(fixed(c.max_object_mm), 9, true);
      if (with_time) o << pad(fixed(c.worst_time, 2), 8, true);
    }
    o << "\n";
  }
}

void worst_joints(std::ostringstream& o, const DiffResult& r, int top) {
  const std::vector<RankedJoint> rows = rank_joints(r);
  const std::size_t shown = std::min(rows.size(), std::size_t(std::max(top, 0)));
  if (shown > 0) worst_joints_rows(o, r, rows, shown);
}

}  // namespace

std::string diff_json(const DiffResult& r) {
  ordered_json j;
  if (r.two_files) {
    j["a"] = r.file_a;
    j["b"] = r.file_b;
  } else {
    j["file"] = r.file_a;
    j["rate_hz"] = r.rate_hz ? ordered_json(*r.rate_hz) : ordered_json(nullptr);
  }
  j["shell_mm"] = r.shell_mm;
  if (r.two_files) {
    j["overall"] = totals_json(r, 0);
    j["structural"] = r.structural;
  } else {
    j["modes"] = ordered_json::object();
    for (std::size_t m = 0; m < r.modes.size(); ++m) j["modes"][r.modes[m]] = totals_json(r, m);
  }
  j["animations"] = ordered_json::array();
  for (std::size_t a = 0; a < r.animations.size(); ++a) {
    const AnimationDiff& ad = r.animations[a];
    ordered_json ja;
    ja["index"] = ad.index;
    if (r.two_files) ja["index_b"] = ad.index_b;
    ja["name"] = ad.name;
    ja["start"] = ad.start;
    ja["end"] = ad.end;
    if (r.two_files) {
      const ordered_json md = mode_json(r, a, 0);  // a named object: items() refers to it
      for (const auto& [k, v] : md.items()) ja[k] = v;
    } else {
      ja["modes"] = ordered_json::object();
      for (std::size_t m = 0; m < r.modes.size(); ++m) ja["modes"][r.modes[m]] = mode_json(r, a, m);
    }
    j["animations"].push_back(std::move(ja));
  }
  j["warnings"] = r.warnings;
  return j.dump(2) + "\n";
}

std::string diff_csv(const DiffResult& r) {
  std::string out = "time,animation,node,mode,angle_deg,object_mm\n";
  char buf[96];
  for (const AnimationDiff& ad : r.animations) {
    const std::string anim = csv_field(anim_label(ad));
    for (const ModeDiff& md : ad.modes) {
      for (const ChannelDiff& c : md.channels) {
        const std::string prefix_node = csv_field(c.node_name);
        const std::size_t n = std::min({md.times.size(), c.angle_deg.size(), c.object_mm.size()});
        for (std::size_t i = 0; i < n; ++i) {
          std::snprintf(buf, sizeof buf, "%.6g", double(md.times[i]));
          out += buf;
          out += ',';
          out += anim;
          out += ',';
          out += prefix_node;
          out += ',';
          out += md.mode;
          std::snprintf(buf, sizeof buf, ",%.6g,%.6g\n", double(c.angle_deg[i]),
                        double(c.object_mm[i]));
          out += buf;
        }
      }
    }
  }
  return out;
}

std::string diff_table(const DiffResult& r, int top) {
  std::ostringstream o;
  table_title(o, r);
  totals_rows(o, r);
  if (r.animations.size() > 1) per_animation_rows(o, r);
  worst_joints(o, r, top);
  return o.str();
}

std::vector<RankedJoint> detail::rank_joints(const DiffResult& r) {
  std::vector<RankedJoint> rows;
  for (std::size_t a = 0; a < r.animations.size(); ++a) {
    const AnimationDiff& ad = r.animations[a];
    if (ad.modes.empty()) continue;
    for (std::size_t c = 0; c < ad.modes[0].channels.size(); ++c) {
      RankedJoint row{a, c, -1.0, 0.0, 0};
      for (std::size_t m = 0; m < ad.modes.size(); ++m) {
        const ChannelDiff& ch = ad.modes[m].channels[c];
        if (ch.max_object_mm > row.mm) row.mm = ch.max_object_mm, row.mode = m;
        row.deg = std::max(row.deg, ch.max_angle_deg);
      }
      rows.push_back(row);
    }
  }
  std::stable_sort(rows.begin(), rows.end(), [](const RankedJoint& x, const RankedJoint& y) {
    return x.mm != y.mm ? x.mm > y.mm : x.deg > y.deg;
  });
  return rows;
}

}  // namespace rotclean
