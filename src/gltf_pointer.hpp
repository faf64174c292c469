// KHR_animation_pointer targets as the loader sees them. A channel target
//   {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": "/nodes/3/rotation"}}}
// animates node 3's rotation exactly as {"node": 3, "path": "rotation"} does; so do translation,
// scale and weights. parse_node_pointer() reads such a pointer by RFC 6901 (the extension's
// pointer syntax) and the glTF Asset Object Model (which properties exist):
// - tokens are decoded (~1 is '/', ~0 is '~'; any other '~' is malformed);
// - an array index is "0" or digits without a leading zero ("/nodes/03/rotation" does not
//   address node 3: RFC 6901 gives it no meaning, so the pointer is invalid);
// - "/nodes/<i>/translation|rotation|scale|weights" is a node TRS or weights target; anything else
//   (materials, cameras, lights, node extensions, single weights like /nodes/0/weights/1) is not
//   one of these and passes through rotclean untouched.
// Invalid pointers (not RFC 6901, or a node TRS spelled wrongly: "/nodes/03/rotation",
// "/nodes/x/rotation", "/nodes/3/rotation/0") throw PointerError saying which rule is broken.
#pragma once
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "rotclean/document.hpp"

namespace rotclean::detail {

struct PointerError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct NodePointer {
  long long node = -1;  // may be out of range: the caller checks it against the node count
  Path path = Path::Rotation;
};

// RFC 6901 reference tokens of `pointer` ("" is the whole document: no tokens).
std::vector<std::string> pointer_tokens(std::string_view pointer);
// The node property `pointer` animates, or nullopt when it is not a node TRS / weights pointer.
std::optional<NodePointer> parse_node_pointer(std::string_view pointer);
// The node property a channel target with path "pointer" animates (nullopt: not a node TRS /
// weights pointer, or no pointer at all, which no player can play: passed through). Throws
// PointerError for an invalid pointer and for a pointer target that also sets "node" (the
// extension: "The animation channel node property MUST NOT be set").
std::optional<NodePointer> channel_node_pointer(const nlohmann::json& target);

}  // namespace rotclean::detail
