// The loader's state (private to gltf_read.cpp and gltf_read_anim.cpp): the file being read,
// its JSON and tinygltf model (SourceFile), the Document being filled, and the checks and
// decoders of each part: the container, JSON and nodes in gltf_read.cpp, animations and the
// accessors they use in gltf_read_anim.cpp. Malformed input throws InputError("<file>: ...").
#pragma once
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "accessor.hpp"
#include "gltf_limits.hpp"
#include "gltf_pointer.hpp"
#include "gltf_validate.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/shared_array.hpp"
#include "source_file.hpp"

namespace rotclean::detail::gltf_read {

using nlohmann::json;

struct Loader {
  std::string name;
  LoadOptions options;
  SourceFile& src;
  Document& doc;
  std::set<int> stride_checked;
  std::set<int> decoded_views;  // EXT_meshopt_compression views already decoded
  // input accessor -> repaired times, shared by the rotation tracks that read them, and by
  // every accessor of the same times (fingerprint -> times)
  std::map<int, SharedArray<float>> inputs;
  std::map<std::string, SharedArray<float>> distinct_inputs;

  [[noreturn]] void fail(const std::string& what) const { throw InputError(name + ": " + what); }

  // Runs a check of gltf_validate.hpp / gltf_limits.hpp, its refusal prefixed with the file.
  template <class Check>
  void check(Check&& run) const {
    try {
      run();
    } catch (const detail::RuleError& e) {
      fail(e.what());
    } catch (const detail::LimitError& e) {
      fail(e.what());
    }
  }

  void repair(const std::string& what, std::size_t& counter, std::size_t n = 1) {
    if (options.strict) fail(what + " (a repairable rule break, refused in strict mode)");
    counter += n;
    doc.warnings.push_back(what);
  }

  // ---- JSON checks before tinygltf sees the file (it trusts some indices) ----

  static bool get_index(const json& o, const char* key, long long& out) {
    auto it = o.find(key);
    if (it == o.end()) return false;
    if (!it->is_number_integer()) return out = -1, true;
    out = it->get<long long>();
    return true;
  }

  const json& array(const char* key) const {
    static const json empty = json::array();
    auto it = src.json.find(key);
    if (it == src.json.end()) return empty;
    if (!it->is_array()) fail(std::string("'") + key + "' is not an array");
    return *it;
  }

  void precheck_json();
  void refuse_khr_meshopt(const json& j) const;
  void precheck_buffer_views(const json& buffers, const json& views) const;
  void precheck_view(std::size_t i, const json& v, const json& buffers,
                     const std::vector<std::size_t>& buffer_lengths) const;
  void precheck_meshopt_view(std::size_t i, const json& v, const json& buffers,
                             const std::vector<std::size_t>& buffer_lengths) const;
  // Every element of array `key` (named `what` in messages) refers to an existing bufferView.
  void precheck_view_refs(const char* key, const char* what, std::size_t views) const;

  // Buffers tinygltf must not load: EXT_meshopt_compression fallback buffers (tagged, or with no
  // uri and referenced by compressed views), which may have no data at all. rotclean decodes the
  // compressed data instead and never reads them.
  std::vector<bool> placeholder_buffers(bool glb) const;

  // The JSON tinygltf parses: the file's, with what it must not see replaced (the writer uses
  // the original JSON anyway). False when nothing needed replacing.
  bool sanitize_for_tinygltf(std::string& out, bool glb);

  bool hide_draco_indices(json& copy) const;

  // The container and the JSON, checked before tinygltf sees them (it trusts some indices).
  void parse_json(std::span<const std::uint8_t> bytes, bool glb, std::string_view& text,
                  std::optional<std::span<const std::uint8_t>>& bin);
  // tinygltf's model (buffers, accessors, animations); images are never decoded.
  void run_tinygltf(std::span<const std::uint8_t> file, std::string_view text,
                    std::optional<std::span<const std::uint8_t>> bin, bool glb,
                    const std::filesystem::path& base);
  // What tinygltf loaded: every buffer as long as it says, the animation cost bounded, the
  // external images present.
  void check_loaded(std::size_t file_size, const std::filesystem::path& base);
  void parse(std::span<const std::uint8_t> bytes, bool glb);

  // ---- structure ----

  void load_nodes();

  // ---- accessors ----

  std::string where(std::size_t a, std::size_t s) const;

  // Replaces the bytes of compressed bufferView `view` in src.model by its decoded data (an
  // extra tinygltf buffer), so that every accessor reader sees plain bytes.
  void decode_view(int view, const std::string& ctx);

  void decode_views_of(int accessor, const std::string& ctx);

  detail::AccessorDesc describe(int accessor, const std::string& ctx);

  std::vector<float> floats(const detail::AccessorDesc& d, int accessor, const std::string& ctx);

  const SharedArray<float>& input_times(int accessor, const std::string& ctx);
  SharedArray<float> shared_times(std::vector<float> t);

  // ---- animations ----

  std::size_t morph_targets(int node) const;

  // The node TRS a path "pointer" target animates (nullopt for other pointers and paths; weights
  // pointers pass through too).
  std::optional<detail::NodePointer> node_pointer(const json& target, const std::string& path,
                                                  const std::string& cctx) const;

  // What a channel targets: the sampler, node (checked), path and whether through
  // KHR_animation_pointer; nullopt when it is not ours (other pointers, node-less extension
  // targets: passed through).
  struct ChannelTarget {
    int sampler = -1;
    int node = -1;
    Path path = Path::Rotation;
    bool pointer = false;
  };
  std::optional<ChannelTarget> read_channel(const json& jc, std::size_t samplers,
                                            const std::string& cctx);
  Interpolation read_interpolation(const tinygltf::AnimationSampler& sampler,
                                   const std::string& sctx) const;
  // The sampler's output as floats, checked against the path (type, elements per key time).
  std::vector<float> read_output(const ChannelTarget& ch, Interpolation interp, int output,
                                 std::size_t keys, const std::string& sctx, const std::string& cctx,
                                 detail::AccessorDesc& d);
  RotationChannel rotation_channel(const ChannelTarget& ch, int channel, int sampler_index,
                                   const tinygltf::AnimationSampler& sampler, Interpolation interp,
                                   const SharedArray<float>& times, const std::vector<float>& v,
                                   const detail::AccessorDesc& d) const;
  void load_channel(std::size_t a, std::size_t c, const json& jc, Animation& out, bool& any);
  void load_animations();
};

}  // namespace rotclean::detail::gltf_read
