#include "gltf_pointer.hpp"

#include <limits>

namespace rotclean::detail {

std::vector<std::string> pointer_tokens(std::string_view pointer) {
  std::vector<std::string> tokens;
  if (pointer.empty()) return tokens;
  if (pointer.front() != '/')
    throw PointerError(
        "does not start with '/' (RFC 6901; the URI-fragment form '#/...' is not "
        "a KHR_animation_pointer pointer)");
  std::string token;
  for (std::size_t i = 1; i <= pointer.size(); ++i) {
    if (i == pointer.size() || pointer[i] == '/') {
      tokens.push_back(std::move(token));
      token.clear();
    } else if (pointer[i] == '~') {
      const char next = i + 1 < pointer.size() ? pointer[i + 1] : '\0';
      if (next != '0' && next != '1')
        throw PointerError("has '~' not followed by 0 or 1 (RFC 6901 escapes are ~0 and ~1)");
      token += next == '0' ? '~' : '/';
      ++i;
    } else {
      token += pointer[i];
    }
  }
  return tokens;
}

namespace {

// An RFC 6901 array index: "0", or a non-zero digit followed by digits.
bool array_index(const std::string& token, long long& out) {
  if (token.empty() || token.size() > 18) return false;
  for (char c : token)
    if (c < '0' || c > '9') return false;
  if (token.size() > 1 && token[0] == '0') return false;
  out = std::stoll(token);
  return true;
}

std::optional<Path> node_property(const std::string& token) {
  if (token == "translation") return Path::Translation;
  if (token == "rotation") return Path::Rotation;
  if (token == "scale") return Path::Scale;
  if (token == "weights") return Path::Weights;
  return std::nullopt;
}

}  // namespace

std::optional<NodePointer> parse_node_pointer(std::string_view pointer) {
  const std::vector<std::string> t = pointer_tokens(pointer);
  if (t.size() < 3 || t[0] != "nodes") return std::nullopt;
  const std::optional<Path> path = node_property(t[2]);
  if (!path) return std::nullopt;  // a node extension or another property: not a TRS track
  NodePointer out;
  out.path = *path;
  if (!array_index(t[1], out.node))
    throw PointerError("'" + t[1] +
                       "' is not a node index (RFC 6901 array indices are 0 or digits without "
                       "a leading zero)");
  if (t.size() == 3) return out;
  if (*path == Path::Weights) return std::nullopt;  // one morph weight (/nodes/i/weights/k)
  throw PointerError("addresses part of the node's " + std::string(to_string(*path)) +
                     ", which the glTF Asset Object Model does not make animatable (only the "
                     "whole property is)");
}

std::optional<NodePointer> channel_node_pointer(const nlohmann::json& target) {
  const auto ext = target.find("extensions");
  if (ext == target.end() || !ext->is_object()) return std::nullopt;
  const auto e = ext->find("KHR_animation_pointer");
  if (e == ext->end() || !e->is_object()) return std::nullopt;
  const auto p = e->find("pointer");
  if (p == e->end() || !p->is_string()) return std::nullopt;
  const std::string pointer = p->get<std::string>();
  if (target.contains("node"))
    throw PointerError("KHR_animation_pointer '" + pointer +
                       "': a pointer target must not also set 'node' (the extension's rule)");
  try {
    return parse_node_pointer(pointer);
  } catch (const PointerError& err) {
    throw PointerError("KHR_animation_pointer '" + pointer + "' " + err.what());
  }
}

}  // namespace rotclean::detail
