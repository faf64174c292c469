// Resource limits of the loader (see gltf_limits.hpp). The costs are estimates calibrated on this
// build (nlohmann + tinygltf): ~85 bytes of parsed JSON and tinygltf::Value per token measured,
// 96 charged; tinygltf's structs by sizeof.
#include "gltf_limits.hpp"

#include <algorithm>
#include <string>

#include "rotclean/document.hpp"

namespace rotclean::detail {
namespace {

constexpr std::size_t kBytesPerToken = 96;
constexpr std::size_t kMiB = std::size_t{1} << 20;

std::string mb(std::size_t bytes) { return std::to_string((bytes + kMiB - 1) / kMiB) + " MiB"; }

std::string over_budget(const std::string& what, std::size_t cost, std::size_t input_bytes) {
  return what + " would take about " + mb(cost) + " of memory, more than rotclean's limit of " +
         mb(memory_budget(input_bytes)) + " for this file (512 MiB, or 32 times the file size)";
}

// Bytes tinygltf (and, for nodes, rotclean's Document) spends per element of a top-level array.
std::size_t element_cost(const std::string& key) {
  if (key == "nodes") return sizeof(tinygltf::Node) + sizeof(Node);
  if (key == "accessors") return sizeof(tinygltf::Accessor);
  if (key == "bufferViews") return sizeof(tinygltf::BufferView);
  if (key == "buffers") return sizeof(tinygltf::Buffer);
  if (key == "meshes") return sizeof(tinygltf::Mesh);
  if (key == "materials") return sizeof(tinygltf::Material);
  if (key == "textures") return sizeof(tinygltf::Texture);
  if (key == "images") return sizeof(tinygltf::Image);
  if (key == "samplers") return sizeof(tinygltf::Sampler);
  if (key == "skins") return sizeof(tinygltf::Skin);
  if (key == "cameras") return sizeof(tinygltf::Camera);
  if (key == "scenes") return sizeof(tinygltf::Scene);
  if (key == "animations") return sizeof(tinygltf::Animation) + sizeof(Animation);
  return 0;
}

// The arrays inside top-level elements that tinygltf turns into big structs: mesh primitives,
// animation channels and samplers (rotclean keeps a ChannelInfo per channel too). Adds their
// count to `items`.
std::size_t nested_cost(const std::string& key, const nlohmann::json& array, std::size_t& items) {
  auto size_of = [&](const nlohmann::json& element, const char* member) -> std::size_t {
    if (!element.is_object()) return 0;
    auto it = element.find(member);
    const std::size_t n = it != element.end() && it->is_array() ? it->size() : 0;
    items += n;
    return n;
  };
  std::size_t cost = 0;
  for (const nlohmann::json& element : array) {
    if (key == "meshes") cost += size_of(element, "primitives") * sizeof(tinygltf::Primitive);
    if (key == "animations") {
      cost +=
          size_of(element, "channels") * (sizeof(tinygltf::AnimationChannel) + sizeof(ChannelInfo));
      cost += size_of(element, "samplers") * sizeof(tinygltf::AnimationSampler);
    }
  }
  return cost;
}

std::size_t count_of(const tinygltf::Model& model, long long accessor, std::size_t& components) {
  components = 0;
  if (accessor < 0 || std::size_t(accessor) >= model.accessors.size()) return 0;
  const tinygltf::Accessor& a = model.accessors[std::size_t(accessor)];
  const int n = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
  components = n > 0 ? std::size_t(n) : 0;
  return a.count;
}

}  // namespace

std::size_t memory_budget(std::size_t input_bytes) {
  const std::size_t floor = 512 * kMiB;
  return input_bytes > floor / 32 ? std::max(floor, 32 * input_bytes) : floor;
}

JsonShape scan_json(std::string_view text, std::size_t input_bytes) {
  JsonShape shape;
  const std::size_t max_tokens = memory_budget(input_bytes) / kBytesPerToken;
  std::size_t depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;  // the escaped character, whatever it is, cannot end the string
      else if (c == '"')
        in_string = false;
      continue;
    }
    switch (c) {
      case '"':
        in_string = true;
        break;
      case '[':
      case '{':
        if (++depth > kMaxJsonDepth)
          throw LimitError("JSON nested deeper than rotclean's nesting limit of " +
                           std::to_string(kMaxJsonDepth) + " levels (at byte " + std::to_string(i) +
                           ")");
        shape.max_depth = std::max(shape.max_depth, depth);
        ++shape.tokens;
        break;
      case ']':
      case '}':
        if (depth > 0) --depth;
        break;
      case ',':
      case ':':
        ++shape.tokens;
        break;
      default:
        break;
    }
    if (shape.tokens > max_tokens)
      throw LimitError("its JSON holds more than " + std::to_string(max_tokens) +
                       " values, which would take more memory than rotclean's limit of " +
                       mb(memory_budget(input_bytes)) +
                       " for this file (512 MiB, or 32 times the file size)");
  }
  return shape;
}

void check_model_cost(const nlohmann::json& j, const JsonShape& shape, std::size_t input_bytes) {
  std::size_t cost = shape.tokens * kBytesPerToken;
  std::string biggest;
  std::size_t biggest_cost = 0;
  if (!j.is_object()) return;
  for (const auto& [key, value] : j.items()) {
    if (!value.is_array()) continue;
    std::size_t inner = 0;
    const std::size_t c = value.size() * element_cost(key) + nested_cost(key, value, inner);
    cost += c;
    if (c > biggest_cost) {
      biggest_cost = c;
      biggest = std::to_string(value.size()) + " " + key;
      if (inner)
        biggest += " (with " + std::to_string(inner) +
                   (key == "meshes" ? " primitives)" : " channels and samplers)");
    }
  }
  if (cost > memory_budget(input_bytes))
    throw LimitError(
        over_budget("its " + biggest + " and the rest of its JSON", cost, input_bytes));
}

void check_animation_cost(const nlohmann::json& j, const tinygltf::Model& model,
                          std::size_t file_bytes) {
  auto anims = j.find("animations");
  if (anims == j.end() || !anims->is_array()) return;
  const std::size_t budget = memory_budget(file_bytes);
  std::size_t floats = 0;  // saturates at the budget: no overflow
  for (std::size_t a = 0; a < anims->size(); ++a) {
    const nlohmann::json& anim = (*anims)[a];
    if (!anim.is_object() || !anim.contains("channels") || !anim.contains("samplers")) continue;
    const nlohmann::json& channels = anim["channels"];
    const nlohmann::json& samplers = anim["samplers"];
    if (!channels.is_array() || !samplers.is_array()) continue;
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const nlohmann::json& ch = channels[c];
      if (!ch.is_object() || !ch.contains("sampler") || !ch["sampler"].is_number_unsigned())
        continue;
      const auto s = ch["sampler"].get<std::size_t>();
      if (s >= samplers.size() || !samplers[s].is_object()) continue;
      for (const char* which : {"input", "output"}) {
        auto it = samplers[s].find(which);
        if (it == samplers[s].end() || !it->is_number_integer()) continue;
        std::size_t components = 0;
        const std::size_t count = count_of(model, it->get<long long>(), components);
        const std::size_t left = (budget - floats * 4) / 4;
        if (components && count > left / components)
          throw LimitError("animation " + std::to_string(a) + " channel " + std::to_string(c) +
                           ": its " + which + " accessor " + std::to_string(it->get<long long>()) +
                           " (count " + std::to_string(count) +
                           ") with the channels before it decodes to more than rotclean's limit "
                           "of " +
                           mb(budget) +
                           " of animation data for this file (512 MiB, or 32 times the file "
                           "and its buffers)");
        floats += count * components;
      }
    }
  }
}

}  // namespace rotclean::detail
