// Rules of the glTF 2.0 specification that rotclean relies on and that no other stage checks
// (docs/robustness.md lists every rule and where it is checked): the asset version, one channel
// per target within an animation, animated nodes without a matrix, a node transform that is a
// matrix or TRS (not both), and a node hierarchy that is a forest. Each check throws RuleError
// naming the object and the rule; the loader prefixes the file name. All run on the JSON or the
// loaded nodes, in time linear in their size.
#pragma once
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "rotclean/document.hpp"

namespace rotclean::detail {

struct RuleError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// asset.version "2.x" (a glTF 1.0 file is named as such), asset.minVersion no newer than 2.0.
void check_asset(const nlohmann::json& j);

// Within one animation no two channels share a target (node and path, or the same
// KHR_animation_pointer), and no animated node has a matrix.
void check_channel_targets(const nlohmann::json& j);

// No node has both a matrix and translation / rotation / scale.
void check_node_transforms(const nlohmann::json& j);

// Every node reaches a root by its parents (no cycle), in one pass over the nodes.
void check_hierarchy(const std::vector<Node>& nodes);

}  // namespace rotclean::detail
