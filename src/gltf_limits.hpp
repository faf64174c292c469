// What one input may cost the loader before rotclean refuses it: the resource limits that keep a
// small or odd file from exhausting the stack or memory (docs/robustness.md, "Resource limits").
//
//  - JSON nesting: at most kMaxJsonDepth levels (real files nest under 20). nlohmann and tinygltf
//    copy and convert JSON recursively, so a deeper file (RFC 8259 allows any depth) would
//    overflow the stack; it is refused by a non-recursive scan of the bytes BEFORE any parse.
//  - Parsed size: the JSON values and glTF objects a file declares are costed (bytes per JSON
//    token, tinygltf's struct per top-level element) before they are built; the estimate may not
//    exceed memory_budget(), so 10 million empty nodes `[{},{},...]` in 30 MB are refused in
//    milliseconds instead of taking gigabytes.
//  - Animation data: what the channels decode to (key times and values as floats, per channel)
//    may not exceed memory_budget() of the file and its buffers, so a 1 KB file with a sparse
//    accessor of count 2^31 (no bufferView, legal: every element zero) or thousands of channels
//    sharing one big output cannot make rotclean allocate gigabytes.
// Every limit is far above what real files need; each refusal names the limit that was hit.
#pragma once
#include <cstddef>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

#include "gltf_tinygltf.hpp"

namespace rotclean::detail {

// A limit was hit: the message says which (the caller prefixes the file name).
struct LimitError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline constexpr std::size_t kMaxJsonDepth = 512;

// Memory a file of `input_bytes` may make rotclean spend on one stage: 512 MiB, or 32 times the
// file when that is more (meshopt-compressed animation data legitimately decodes to ~20x).
std::size_t memory_budget(std::size_t input_bytes);

struct JsonShape {
  std::size_t max_depth = 0;  // deepest nesting of arrays / objects
  std::size_t tokens = 0;     // '{', '[', ',' and ':' outside strings: ~ the JSON values
};

// One pass over JSON text, no recursion, strings and escapes skipped; stops and throws
// LimitError as soon as the nesting passes kMaxJsonDepth or the token cost passes the budget.
// It does not validate the syntax (the parser does that afterwards).
JsonShape scan_json(std::string_view text, std::size_t input_bytes);

// After the JSON parse, before tinygltf builds its model: the estimated size of that model (its
// struct for every element of a top-level array) plus the JSON's, against the budget.
void check_model_cost(const nlohmann::json& j, const JsonShape& shape, std::size_t input_bytes);

// Before any accessor is decoded: the floats every animation channel decodes to (its input and
// output, counted per channel), against memory_budget(file_bytes) (file_bytes: the file and
// every buffer it loaded).
void check_animation_cost(const nlohmann::json& j, const tinygltf::Model& model,
                          std::size_t file_bytes);

}  // namespace rotclean::detail
