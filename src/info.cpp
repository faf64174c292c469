// `rotclean info`: a summary of what a loaded document holds. Everything is computed from the
// decoded source tracks, before any cleaning: sign flips are consecutive LINEAR / STEP rotation
// keys with a negative dot product (legal, but they defeat naive blending and compression);
// non-unit keys are off unit length by more than 1e-3.
#include "rotclean/info.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace rotclean {

namespace {

const char* component_name(int component_type) {
  switch (component_type) {
    case 5120:
      return "byte";
    case 5121:
      return "ubyte";
    case 5122:
      return "short";
    case 5123:
      return "ushort";
    case 5125:
      return "uint";
    case 5126:
      return "float";
  }
  return "unknown";
}

std::string component_label(const ChannelInfo& c) {
  std::string s = component_name(c.component_type);
  if (c.normalized && c.component_type != 5126) s += " normalized";
  return s;
}

std::size_t sign_flips(const RotationTrack& track) {
  if (track.interpolation == Interpolation::CubicSpline) return 0;  // no short-arc rule
  std::size_t n = 0;
  for (std::size_t i = 1; i < track.values.size(); ++i) {
    const glm::quat& a = track.values[i - 1];
    const glm::quat& b = track.values[i];
    double d = double(a.x) * b.x + double(a.y) * b.y + double(a.z) * b.z + double(a.w) * b.w;
    if (d < 0.0) ++n;
  }
  return n;
}

std::size_t non_unit(const RotationTrack& track) {
  std::size_t n = 0;
  for (const glm::quat& q : track.values) {
    double len =
        std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z + double(q.w) * q.w);
    if (!(std::abs(len - 1.0) <= 1e-3)) ++n;
  }
  return n;
}

// Key rate: the median interval between consecutive keys of every track with times. The keys
// are "uniform" when every interval is a whole multiple of that median (tracks sampled at a
// sub-rate, or two-key constant tracks spanning the clip, still sit on the grid).
struct KeyRate {
  double hz = 0.0;  // 0 when no track has two keys
  bool uniform = false;
};

KeyRate key_rate(const Animation& anim) {
  std::vector<double> intervals;
  auto add = [&intervals](const std::vector<float>& times) {
    for (std::size_t i = 1; i < times.size(); ++i)
      intervals.push_back(double(times[i]) - double(times[i - 1]));
  };
  for (const auto& r : anim.rotations) add(r.track.times);
  for (const auto& t : anim.translations) add(t.track.times);
  for (const auto& s : anim.scales) add(s.track.times);
  KeyRate rate;
  if (intervals.empty()) return rate;
  std::vector<double> sorted = intervals;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  if (!(median > 0.0)) return rate;
  rate.hz = 1.0 / median;
  rate.uniform = true;
  for (double d : intervals) {
    const double k = std::max(1.0, std::round(d / median));
    if (std::abs(d - k * median) > 1e-3 * median * k + 1e-6) {
      rate.uniform = false;
      break;
    }
  }
  return rate;
}

struct PathSummary {
  std::size_t channels = 0;
  std::size_t pointer_channels = 0;  // of which animated through KHR_animation_pointer
  std::size_t keys = 0;
  std::set<std::string> interpolations;
  std::set<std::string> component_types;
};

struct AnimationSummary {
  KeyRate rate;
  std::map<Path, PathSummary> paths;
  std::size_t sign_flips = 0;
  std::size_t flipped_channels = 0;
  std::size_t non_unit = 0;
  std::map<int, std::pair<std::size_t, std::size_t>> per_channel;  // channel -> flips, non-unit
};

AnimationSummary summarize(const Animation& anim) {
  AnimationSummary s;
  s.rate = key_rate(anim);
  for (const ChannelInfo& c : anim.channels) {
    PathSummary& p = s.paths[c.path];
    p.channels += 1;
    p.pointer_channels += c.pointer;
    p.keys += c.keys;
    p.interpolations.insert(to_string(c.interpolation));
    p.component_types.insert(component_label(c));
  }
  for (const RotationChannel& r : anim.rotations) {
    const std::size_t flips = sign_flips(r.track), bad = non_unit(r.track);
    s.sign_flips += flips;
    s.flipped_channels += flips > 0;
    s.non_unit += bad;
    s.per_channel[r.channel] = {flips, bad};
  }
  return s;
}

std::string join(const std::set<std::string>& items) {
  std::string s;
  for (const auto& item : items) s += (s.empty() ? "" : ", ") + item;
  return s;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string plural(std::size_t n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

const Path kPaths[] = {Path::Rotation, Path::Translation, Path::Scale, Path::Weights};

nlohmann::json skins_json(const Document& doc) {
  nlohmann::json skins = nlohmann::json::array();
  for (std::size_t i = 0; i < doc.skins.size(); ++i)
    skins.push_back(
        {{"index", i}, {"name", doc.skins[i].name}, {"joints", doc.skins[i].joints.size()}});
  return skins;
}

nlohmann::json channel_json(const Document& doc, const ChannelInfo& c,
                            const AnimationSummary& sum) {
  const bool in_range = c.node >= 0 && static_cast<std::size_t>(c.node) < doc.nodes.size();
  nlohmann::json cj = {{"channel", c.channel},
                       {"node", c.node},
                       {"node_name", in_range ? doc.nodes[std::size_t(c.node)].name : ""},
                       {"joint", in_range && doc.nodes[std::size_t(c.node)].is_joint},
                       {"path", to_string(c.path)},
                       {"pointer", c.pointer},
                       {"interpolation", to_string(c.interpolation)},
                       {"keys", c.keys},
                       {"component_type", component_name(c.component_type)},
                       {"normalized", c.normalized}};
  auto it = sum.per_channel.find(c.channel);
  if (c.path == Path::Rotation && it != sum.per_channel.end()) {
    cj["sign_flips"] = it->second.first;
    cj["non_unit_keys"] = it->second.second;
  }
  return cj;
}

nlohmann::json animation_json(const Document& doc, std::size_t i, const AnimationSummary& sum) {
  const Animation& a = doc.animations[i];
  nlohmann::json paths = nlohmann::json::object();
  for (const auto& [path, p] : sum.paths)
    paths[to_string(path)] = {{"channels", p.channels},
                              {"pointer_channels", p.pointer_channels},
                              {"keys", p.keys},
                              {"interpolations", p.interpolations},
                              {"component_types", p.component_types}};
  nlohmann::json channels = nlohmann::json::array();
  for (const ChannelInfo& c : a.channels) channels.push_back(channel_json(doc, c, sum));
  return {{"index", i},
          {"name", a.name},
          {"start", a.start},
          {"end", a.end},
          {"duration", a.end - a.start},
          {"key_rate_hz", sum.rate.hz > 0.0 ? nlohmann::json(sum.rate.hz) : nullptr},
          {"uniform", sum.rate.uniform},
          {"paths", paths},
          {"sign_flips", sum.sign_flips},
          {"non_unit_keys", sum.non_unit},
          {"channels", channels}};
}

}  // namespace

std::string info_text(const Document& doc) {
  std::string s = doc.path.string() + "\n";
  s += "  " + plural(doc.nodes.size(), "node") + ", " + plural(doc.skins.size(), "skin") + ", " +
       plural(doc.animations.size(), "animation") + "\n";
  for (std::size_t i = 0; i < doc.skins.size(); ++i) {
    s += "  skin " + std::to_string(i);
    if (!doc.skins[i].name.empty()) s += " \"" + doc.skins[i].name + "\"";
    s += ": " + plural(doc.skins[i].joints.size(), "joint") + "\n";
  }
  for (std::size_t i = 0; i < doc.animations.size(); ++i) {
    const Animation& a = doc.animations[i];
    const AnimationSummary sum = summarize(a);
    s += "  animation " + std::to_string(i);
    if (!a.name.empty()) s += " \"" + a.name + "\"";
    s += ": " + fmt("%.3f", a.end - a.start) + " s (" + fmt("%.3f", a.start) + " to " +
         fmt("%.3f", a.end) + "), ";
    if (sum.rate.hz <= 0.0)
      s += "single keys";
    else if (sum.rate.uniform)
      s += "keys at " + fmt("%.4g", sum.rate.hz) + " Hz";
    else
      s += "irregular keys (median interval " + fmt("%.4g", 1.0 / sum.rate.hz) + " s)";
    s += "\n";
    for (Path path : kPaths) {
      auto it = sum.paths.find(path);
      if (it == sum.paths.end()) continue;
      const PathSummary& p = it->second;
      char buf[64];
      std::snprintf(buf, sizeof buf, "    %-12s", to_string(path));
      s += buf + plural(p.channels, "channel") +
           (p.pointer_channels
                ? " (" + std::to_string(p.pointer_channels) + " through KHR_animation_pointer)"
                : std::string()) +
           ", " + plural(p.keys, "key") + ", " + join(p.interpolations) + ", " +
           join(p.component_types) + "\n";
    }
    if (!a.rotations.empty())
      s += "    sign flips: " + std::to_string(sum.sign_flips) + " (in " +
           plural(sum.flipped_channels, "channel") +
           "); non-unit keys: " + std::to_string(sum.non_unit) + "\n";
  }
  if (!doc.warnings.empty())
    s += "  " + plural(doc.warnings.size(), "repair") + " on load (see the warnings)\n";
  return s;
}

std::string info_json(const Document& doc) {
  nlohmann::json j;
  j["file"] = doc.path.string();
  j["nodes"] = doc.nodes.size();
  j["skins"] = skins_json(doc);
  nlohmann::json anims = nlohmann::json::array();
  std::size_t total_flips = 0, total_non_unit = 0, total_channels = 0;
  for (std::size_t i = 0; i < doc.animations.size(); ++i) {
    const AnimationSummary sum = summarize(doc.animations[i]);
    total_flips += sum.sign_flips;
    total_non_unit += sum.non_unit;
    total_channels += doc.animations[i].channels.size();
    anims.push_back(animation_json(doc, i, sum));
  }
  j["animations"] = anims;
  j["totals"] = {{"animations", doc.animations.size()},
                 {"channels", total_channels},
                 {"sign_flips", total_flips},
                 {"non_unit_keys", total_non_unit}};
  j["warnings"] = doc.warnings;
  j["repairs"] = {{"strided_accessors", doc.repairs.strided_accessors},
                  {"min_max_fixed", doc.repairs.min_max_fixed},
                  {"duplicate_times", doc.repairs.duplicate_times}};
  return j.dump(2) + "\n";
}

}  // namespace rotclean
