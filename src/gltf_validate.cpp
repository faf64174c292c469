// glTF 2.0 rules checked outside the accessor reader (see gltf_validate.hpp).
#include "gltf_validate.hpp"

#include <map>
#include <optional>
#include <string>
#include <utility>

#include "gltf_pointer.hpp"

namespace rotclean::detail {
namespace {

using nlohmann::json;

// "MAJOR.MINOR" as the schema's pattern ^[0-9]+\.[0-9]+$ wants; false otherwise.
bool parse_version(const std::string& s, long& major, long& minor) {
  const std::size_t dot = s.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == s.size() || s.size() > 20) return false;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (i != dot && (s[i] < '0' || s[i] > '9')) return false;
  major = std::stol(s.substr(0, dot));
  minor = std::stol(s.substr(dot + 1));
  return true;
}

// glTF 1.0 keeps its objects in dictionaries ("nodes": {"node_1": {...}}) where 2.0 has arrays.
bool looks_like_gltf1(const json& j) {
  for (const char* key : {"accessors", "bufferViews", "buffers", "nodes", "meshes", "animations"})
    if (j.contains(key) && j[key].is_object()) return true;
  return false;
}

const char* const kNotSupported = "glTF 1.0 is not supported: rotclean reads glTF 2.0";

}  // namespace

void check_asset(const json& j) {
  auto asset = j.find("asset");
  if (asset == j.end() || !asset->is_object() || !asset->contains("version")) {
    if (looks_like_gltf1(j))
      throw RuleError(std::string(kNotSupported) + " (this file has no asset.version and keeps " +
                      "its objects in dictionaries, as glTF 1.0 does)");
    throw RuleError(
        "asset.version is missing (glTF 2.0 requires an 'asset' object whose version is \"2.0\")");
  }
  const json& version = (*asset)["version"];
  if (!version.is_string())
    throw RuleError("asset.version is not a string (glTF 2.0 requires \"2.0\")");
  const std::string v = version.get<std::string>();
  long major = 0, minor = 0;
  if (v.rfind("1.", 0) == 0 || v == "1")
    throw RuleError(std::string(kNotSupported) + " (asset.version is \"" + v + "\")");
  if (!parse_version(v, major, minor))
    throw RuleError("asset.version \"" + v +
                    "\" is not of the form MAJOR.MINOR (glTF 2.0: \"2.0\")");
  if (major != 2) throw RuleError("asset.version is \"" + v + "\": rotclean reads glTF 2.0 only");
  auto min_version = asset->find("minVersion");
  if (min_version == asset->end()) return;
  long min_major = 0, min_minor = 0;
  if (!min_version->is_string() ||
      !parse_version(min_version->get<std::string>(), min_major, min_minor))
    throw RuleError("asset.minVersion is not of the form MAJOR.MINOR");
  const std::string mv = min_version->get<std::string>();
  if (std::make_pair(min_major, min_minor) > std::make_pair(major, minor))
    throw RuleError("asset.minVersion \"" + mv + "\" is newer than asset.version \"" + v +
                    "\" (it must not be greater)");
  if (std::make_pair(min_major, min_minor) > std::make_pair(2L, 0L))
    throw RuleError("asset.minVersion is \"" + mv +
                    "\": the file needs a glTF newer than 2.0, which rotclean reads");
}

namespace {

// What a channel animates, as the key two channels of one animation must not share: a node's
// property (by path or by a KHR_animation_pointer to a node's TRS / weights: the same target
// either way), or another pointer by its text.
struct AnimatedTarget {
  std::string key;
  std::optional<std::size_t> node;
};

std::optional<AnimatedTarget> pointer_target(const json& t) {
  const json* ext = t.contains("extensions") && t["extensions"].is_object() &&
                            t["extensions"].contains("KHR_animation_pointer")
                        ? &t["extensions"]["KHR_animation_pointer"]
                        : nullptr;
  if (!ext || !ext->is_object() || !ext->contains("pointer") || !(*ext)["pointer"].is_string())
    return std::nullopt;
  const std::string pointer = (*ext)["pointer"].get<std::string>();
  std::optional<std::size_t> node;
  std::string animated;
  try {
    if (const auto np = parse_node_pointer(pointer); np && np->node >= 0) {
      node = static_cast<std::size_t>(np->node);
      animated = to_string(np->path);
    }
  } catch (const PointerError&) {
    // An invalid pointer is the reader's to report, naming the rule it breaks.
  }
  if (node) return AnimatedTarget{"node " + std::to_string(*node) + " " + animated, node};
  return AnimatedTarget{"pointer " + pointer, std::nullopt};
}

// nullopt for a channel without a target this check can compare (the reader reports it).
std::optional<AnimatedTarget> animated_target(const json& ch) {
  if (!ch.is_object() || !ch.contains("target") || !ch["target"].is_object()) return std::nullopt;
  const json& t = ch["target"];
  if (!t.contains("path") || !t["path"].is_string()) return std::nullopt;
  const std::string path = t["path"].get<std::string>();
  if (path == "pointer") return pointer_target(t);
  if (!t.contains("node") || !t["node"].is_number_unsigned()) return std::nullopt;
  const std::size_t node = t["node"].get<std::size_t>();
  return AnimatedTarget{"node " + std::to_string(node) + " " + path, node};
}

}  // namespace

void check_channel_targets(const json& j) {
  auto anims = j.find("animations");
  if (anims == j.end() || !anims->is_array()) return;
  const json* nodes = j.contains("nodes") && j["nodes"].is_array() ? &j["nodes"] : nullptr;
  for (std::size_t a = 0; a < anims->size(); ++a) {
    const json& anim = (*anims)[a];
    if (!anim.is_object() || !anim.contains("channels") || !anim["channels"].is_array()) continue;
    const json& channels = anim["channels"];
    std::map<std::string, std::size_t> first;  // target -> first channel using it
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const std::optional<AnimatedTarget> target = animated_target(channels[c]);
      if (!target) continue;
      const std::optional<std::size_t> node = target->node;
      if (node && nodes && *node < nodes->size() && (*nodes)[*node].is_object() &&
          (*nodes)[*node].contains("matrix"))
        throw RuleError("animation " + std::to_string(a) + " channel " + std::to_string(c) +
                        " animates node " + std::to_string(*node) +
                        ", which has a matrix (an animated node must use translation, "
                        "rotation and scale, never matrix)");
      auto [it, added] = first.emplace(target->key, c);
      if (!added)
        throw RuleError("animation " + std::to_string(a) + ": channels " +
                        std::to_string(it->second) + " and " + std::to_string(c) + " both target " +
                        target->key +
                        " (within one animation each target may be used only once; which one "
                        "plays is undefined)");
    }
  }
}

void check_node_transforms(const json& j) {
  auto nodes = j.find("nodes");
  if (nodes == j.end() || !nodes->is_array()) return;
  for (std::size_t i = 0; i < nodes->size(); ++i) {
    const json& n = (*nodes)[i];
    if (!n.is_object() || !n.contains("matrix")) continue;
    for (const char* trs : {"translation", "rotation", "scale"})
      if (n.contains(trs))
        throw RuleError("node " + std::to_string(i) + " has both a matrix and a " + trs +
                        " (a node's local transform is one or the other, never both)");
  }
}

void check_hierarchy(const std::vector<Node>& nodes) {
  // 0: not seen, 1: on the current walk up, 2: reaches a root. Each node is walked once.
  std::vector<unsigned char> state(nodes.size(), 0);
  std::vector<std::size_t> walk;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    walk.clear();
    std::size_t v = i;
    while (state[v] == 0) {
      state[v] = 1;
      walk.push_back(v);
      const int p = nodes[v].parent;
      if (p < 0 || std::size_t(p) >= nodes.size()) break;
      v = std::size_t(p);
      if (state[v] == 1)
        throw RuleError("the node hierarchy has a cycle through node " + std::to_string(v));
    }
    for (std::size_t w : walk) state[w] = 2;
  }
}

}  // namespace rotclean::detail
