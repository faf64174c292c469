// The writer (gltf_io.hpp). It edits the ORIGINAL JSON rather than re-serializing tinygltf's
// model (which would add defaults, re-encode images and lose unknown data):
// - every animation sampler gets fresh, tightly packed accessors: inputs are float with min/max,
//   shared by content (equal times share one accessor); rotation outputs are written from the
//   document's tracks in their encoding; other outputs are copied element-exact (same
//   componentType, stride removed, sparse densified);
// - accessors and bufferViews no longer referenced are dropped and every reference renumbered,
//   unless the file uses an extension that might reference them unseen: then nothing old is
//   dropped or renumbered, new data is only appended ("safe mode");
// - buffers are merged into one (the GLB BIN chunk, or <stem>.bin beside a .gltf); external
//   images are embedded in a .glb, or copied beside a .gltf written to another folder.
// Files are written atomically: temporary file in the destination folder, fsync, rename.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "accessor.hpp"
#include "fingerprint.hpp"
#include "glb.hpp"
#include "gltf_accessor.hpp"
#include "gltf_image.hpp"
#include "gltf_meshopt.hpp"
#include "gltf_uri.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/meshopt_quat.hpp"
#include "rotclean/quat.hpp"
#include "source_file.hpp"

namespace rotclean {
namespace fs = std::filesystem;
using detail::Fingerprint;
using detail::is_data_uri;
using detail::uri_decode;
using nlohmann::json;

namespace {

// Extensions known not to reference accessors, bufferViews or buffers from places this writer
// does not renumber. Any other extension in extensionsUsed switches to safe mode.
const std::set<std::string> kHarmlessExtensions = {
    "KHR_materials_clearcoat", "KHR_materials_ior", "KHR_materials_sheen", "KHR_materials_specular",
    "KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_iridescence",
    "KHR_materials_anisotropy", "KHR_materials_emissive_strength", "KHR_materials_unlit",
    "KHR_materials_pbrSpecularGlossiness", "KHR_materials_variants", "KHR_materials_dispersion",
    "KHR_materials_diffuse_transmission", "KHR_texture_transform", "KHR_texture_basisu",
    "EXT_texture_webp", "EXT_texture_avif", "MSFT_texture_dds", "KHR_lights_punctual",
    "KHR_mesh_quantization", "KHR_xmp_json_ld", "KHR_xmp", "KHR_animation_pointer",
    "KHR_node_visibility", "EXT_lights_image_based",
    // Referencing ones this writer renumbers:
    "KHR_draco_mesh_compression", "EXT_mesh_gpu_instancing", "EXT_meshopt_compression"};

enum class Target { Glb, Gltf };

struct FileCopy {
  fs::path from;
  std::string uri;  // relative to the output folder, percent-encoded
};

struct Plan {
  json j;
  std::vector<std::uint8_t> bin;  // buffer 0 of the output
  std::vector<FileCopy> copies;   // external files to place beside a .gltf
};

const json* find_path(const json& o, std::initializer_list<const char*> keys) {
  const json* p = &o;
  for (const char* k : keys) {
    if (!p->is_object()) return nullptr;
    auto it = p->find(k);
    if (it == p->end()) return nullptr;
    p = &*it;
  }
  return p;
}

json* find_path(json& o, std::initializer_list<const char*> keys) {
  return const_cast<json*>(find_path(static_cast<const json&>(o), keys));
}

// Calls f(json& index) for every accessor reference outside animations.
template <class F>
void for_each_accessor_ref(json& j, F&& f) {
  auto each_value = [&](json* obj) {
    if (obj && obj->is_object())
      for (auto& [k, v] : obj->items())
        if (v.is_number_integer()) f(v);
  };
  if (json* meshes = find_path(j, {"meshes"}); meshes && meshes->is_array())
    for (json& mesh : *meshes)
      if (json* prims = find_path(mesh, {"primitives"}); prims && prims->is_array())
        for (json& prim : *prims) {
          each_value(find_path(prim, {"attributes"}));
          if (json* idx = find_path(prim, {"indices"}); idx && idx->is_number_integer()) f(*idx);
          if (json* targets = find_path(prim, {"targets"}); targets && targets->is_array())
            for (json& t : *targets) each_value(&t);
        }
  if (json* skins = find_path(j, {"skins"}); skins && skins->is_array())
    for (json& skin : *skins)
      if (json* ibm = find_path(skin, {"inverseBindMatrices"}); ibm && ibm->is_number_integer())
        f(*ibm);
  if (json* nodes = find_path(j, {"nodes"}); nodes && nodes->is_array())
    for (json& node : *nodes)
      each_value(find_path(node, {"extensions", "EXT_mesh_gpu_instancing", "attributes"}));
}

// Calls f(json& index) for every bufferView reference outside accessors.
template <class F>
void for_each_view_ref_outside_accessors(json& j, F&& f) {
  if (json* images = find_path(j, {"images"}); images && images->is_array())
    for (json& image : *images)
      if (json* v = find_path(image, {"bufferView"}); v && v->is_number_integer()) f(*v);
  if (json* meshes = find_path(j, {"meshes"}); meshes && meshes->is_array())
    for (json& mesh : *meshes)
      if (json* prims = find_path(mesh, {"primitives"}); prims && prims->is_array())
        for (json& prim : *prims)
          if (json* v = find_path(prim, {"extensions", "KHR_draco_mesh_compression", "bufferView"});
              v && v->is_number_integer())
            f(*v);
}

template <class F>
void for_each_view_ref_of_accessor(json& a, F&& f) {
  if (json* v = find_path(a, {"bufferView"}); v && v->is_number_integer()) f(*v);
  if (json* v = find_path(a, {"sparse", "indices", "bufferView"}); v && v->is_number_integer())
    f(*v);
  if (json* v = find_path(a, {"sparse", "values", "bufferView"}); v && v->is_number_integer())
    f(*v);
}

std::vector<std::uint8_t> read_file(const fs::path& p, const std::string& out_name) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw OutputError(out_name + ": cannot read " + p.string() + " to embed it");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// ---- building the output ------------------------------------------------------------------

// A bufferView the writer creates. With meshopt_stride > 0 it is stored EXT_meshopt_compression
// mode ATTRIBUTES: `bytes` (already filtered) are the decoded data, count = size / stride.
struct NewView {
  std::vector<std::uint8_t> bytes;
  std::size_t meshopt_stride = 0;
  detail::MeshoptFilter filter = detail::MeshoptFilter::None;
};

// How an animation accessor's view is stored: plain, or compressed (stride, filter).
struct Storage {
  std::size_t meshopt_stride = 0;  // 0: plain
  detail::MeshoptFilter filter = detail::MeshoptFilter::None;
};

struct Builder {
  Builder(const Document& d, const SourceFile& s, Target t, std::string name, const WriteOptions& o)
      : doc(d), src(s), target(t), out_name(std::move(name)), options(o) {}
  const Document& doc;
  const SourceFile& src;
  Target target;
  std::string out_name;
  WriteOptions options;
  Plan plan;
  bool safe = false;

  std::size_t old_accessor_count = 0, old_view_count = 0;
  std::vector<int> accessor_map, view_map;  // old index -> new index (-1: dropped)
  std::size_t kept_accessors = 0, kept_views = 0;

  // New accessors (JSON with "bufferView" relative to the new views) and their data.
  std::vector<json> new_accessors;
  std::vector<NewView> new_views;
  // Accessors written so far by their JSON, storage and a fingerprint of their bytes; each entry
  // says where its bytes are, so that a match is confirmed byte for byte (the bytes themselves
  // are not kept a second time as a key).
  struct StoredAccessor {
    int index;
    int view;  // -1: no bytes
    std::size_t offset;
  };
  std::map<std::string, std::vector<StoredAccessor>> accessor_by_content;
  std::map<int, int> copied_output;  // old output accessor -> new accessor
  // (stride, filter, componentType) -> the new compressed view holding such accessors.
  std::map<std::tuple<std::size_t, int, int>, int> compressed_view;

  [[noreturn]] void internal(const std::string& what) const {
    throw OutputError(out_name + ": cannot write: " + what);
  }

  const json& source_array(const char* key) const {
    static const json empty = json::array();
    auto it = src.json.find(key);
    return it != src.json.end() && it->is_array() ? *it : empty;
  }

  void decide_mode() {
    const json* used = find_path(src.json, {"extensionsUsed"});
    if (used && used->is_array())
      for (const json& e : *used)
        if (!e.is_string() || !kHarmlessExtensions.count(e.get<std::string>())) safe = true;
  }

  // Marks what survives: every accessor and view referenced outside rebuilt animation data.
  void mark() {
    old_accessor_count = source_array("accessors").size();
    old_view_count = source_array("bufferViews").size();
    std::vector<bool> acc(old_accessor_count, safe), view(old_view_count, safe);
    json& j = plan.j;
    auto keep_acc = [&](json& v) {
      long long i = v.get<long long>();
      if (i >= 0 && std::size_t(i) < acc.size()) acc[std::size_t(i)] = true;
    };
    for_each_accessor_ref(j, keep_acc);
    if (json* anims = find_path(j, {"animations"}); anims && anims->is_array())
      for (std::size_t a = 0; a < anims->size(); ++a) {
        json& anim = (*anims)[a];
        const json* channels = find_path(anim, {"channels"});
        json* samplers = find_path(anim, {"samplers"});
        if (!channels || !samplers) continue;
        for (std::size_t c = 0; c < channels->size(); ++c) {
          if (a >= src.skipped_channel.size() || c >= src.skipped_channel[a].size() ||
              !src.skipped_channel[a][c])
            continue;
          long long s = (*channels)[c].value("sampler", -1LL);
          if (s < 0 || std::size_t(s) >= samplers->size()) continue;
          for (const char* k : {"input", "output"})
            if (json* v = find_path((*samplers)[std::size_t(s)], {k}); v && v->is_number_integer())
              keep_acc(*v);
        }
      }
    auto keep_view = [&](json& v) {
      long long i = v.get<long long>();
      if (i >= 0 && std::size_t(i) < view.size()) view[std::size_t(i)] = true;
    };
    for_each_view_ref_outside_accessors(j, keep_view);
    for (std::size_t i = 0; i < old_accessor_count; ++i)
      if (acc[i]) for_each_view_ref_of_accessor(j["accessors"][i], keep_view);
    accessor_map.assign(old_accessor_count, -1);
    view_map.assign(old_view_count, -1);
    for (std::size_t i = 0; i < old_accessor_count; ++i)
      if (acc[i]) accessor_map[i] = int(kept_accessors++);
    for (std::size_t i = 0; i < old_view_count; ++i)
      if (view[i]) view_map[i] = int(kept_views++);
  }

  int new_view(std::vector<std::uint8_t> bytes, Storage storage = {}) {
    new_views.push_back({std::move(bytes), storage.meshopt_stride, storage.filter});
    return int(kept_views + new_views.size() - 1);
  }

  // With WriteOptions::meshopt, animation data of `element_size` bytes per element is stored
  // compressed when the codec can take it (mode ATTRIBUTES needs a stride multiple of 4).
  Storage animation_storage(std::size_t element_size,
                            detail::MeshoptFilter filter = detail::MeshoptFilter::None) const {
    if (!options.meshopt || element_size == 0 || element_size % 4 != 0 || element_size > 256)
      return {};
    return {element_size, filter};
  }

  // A new tightly packed accessor, shared with any earlier one of identical content. Compressed
  // accessors of one stride and filter share one bufferView (one stream, as gltfpack does): each
  // stream costs a header and a 32-byte tail, which on short tracks is a large part of the data.
  bool same_bytes(const StoredAccessor& s, std::span<const std::uint8_t> bytes) const {
    if (s.view < 0) return bytes.empty();
    const std::vector<std::uint8_t>& v = new_views[std::size_t(s.view) - kept_views].bytes;
    return s.offset <= v.size() && bytes.size() <= v.size() - s.offset &&
           std::equal(bytes.begin(), bytes.end(), v.begin() + std::ptrdiff_t(s.offset));
  }

  int add_accessor(json a, std::vector<std::uint8_t> bytes, Storage storage = {}) {
    std::string key = a.dump();
    key += '/' + std::to_string(storage.meshopt_stride) + detail::to_string(storage.filter) + '/';
    Fingerprint f;
    f.add(bytes.data(), bytes.size());
    key += f.bytes() + std::to_string(bytes.size());
    std::vector<StoredAccessor>& same_key = accessor_by_content[key];
    for (const StoredAccessor& s : same_key)
      if (same_bytes(s, bytes)) return s.index;
    StoredAccessor stored{0, -1, 0};
    if (!bytes.empty() && storage.meshopt_stride > 0) {
      // Like data with like (times apart from byte quaternions of the same stride).
      const auto group =
          std::make_tuple(storage.meshopt_stride, int(storage.filter), a.value("componentType", 0));
      auto view = compressed_view.find(group);
      if (view == compressed_view.end())
        view = compressed_view.emplace(group, new_view({}, storage)).first;
      std::vector<std::uint8_t>& stream = new_views[std::size_t(view->second) - kept_views].bytes;
      if (!stream.empty()) a["byteOffset"] = stream.size();  // a multiple of the stride
      stored = {0, view->second, stream.size()};
      stream.insert(stream.end(), bytes.begin(), bytes.end());
      a["bufferView"] = view->second;
    } else if (!bytes.empty()) {
      stored.view = new_view(std::move(bytes), storage);
      a["bufferView"] = stored.view;
    }
    new_accessors.push_back(std::move(a));
    const int index = int(kept_accessors + new_accessors.size() - 1);
    stored.index = index;
    same_key.push_back(stored);
    return index;
  }

  int add_times(const std::vector<float>& times, const std::string& ctx) {
    if (times.empty()) internal(ctx + " has no keys");
    for (std::size_t i = 0; i < times.size(); ++i)
      if (!std::isfinite(times[i]) || times[i] < 0 || (i > 0 && !(times[i] > times[i - 1])))
        internal(ctx + ": key times are not finite, non-negative and strictly increasing");
    std::vector<std::uint8_t> bytes(times.size() * 4);
    std::memcpy(bytes.data(), times.data(), bytes.size());
    json a = {{"componentType", detail::kFloat},
              {"count", times.size()},
              {"type", "SCALAR"},
              {"min", {double(times.front())}},
              {"max", {double(times.back())}}};
    // Times keep every bit: filter NONE (the extension advises against lossy filters on inputs).
    return add_accessor(std::move(a), std::move(bytes), animation_storage(4));
  }

  int add_rotation_output(const RotationChannel& r, const std::string& ctx) {
    const RotationTrack& t = r.track;
    const bool cubic = t.interpolation == Interpolation::CubicSpline;
    if (t.values.size() != t.times.size() || (cubic && (t.in_tangents.size() != t.times.size() ||
                                                        t.out_tangents.size() != t.times.size())))
      internal(ctx + ": the track's values and times do not match");
    std::vector<float> c;
    c.reserve(t.values.size() * (cubic ? 12 : 4));
    auto put = [&](const glm::quat& q) {
      auto xyzw = quat_to_xyzw(q);
      c.insert(c.end(), xyzw.begin(), xyzw.end());
    };
    for (std::size_t k = 0; k < t.values.size(); ++k) {
      if (cubic) put(t.in_tangents[k]);
      put(t.values[k]);
      if (cubic) put(t.out_tangents[k]);
    }
    for (float v : c)
      if (!std::isfinite(v)) internal(ctx + ": the track has a non-finite value");
    Encoding enc = r.encoding;
    if (enc != Encoding::Float &&
        std::any_of(c.begin(), c.end(), [](float v) { return std::abs(v) > 1.0f; }))
      enc = Encoding::Float;  // tangents beyond [-1, 1] cannot be stored normalized
    std::vector<std::uint8_t> bytes;
    json a = {{"count", c.size() / 4}, {"type", "VEC4"}};
    if (!r.compressed_at.empty()) a["extras"] = {{"rotclean_budget", r.compressed_at}};
    if (options.meshopt && enc == Encoding::Int16 && r.meshopt_bits > 0 && !cubic) {
      // The QUATERNION filter: exactly meshopt_quat_encode(values, bits), the keys the pipeline
      // measured through meshopt_quat_roundtrip (CUBICSPLINE tangents are not unit quaternions
      // and cannot be filtered: such tracks fall through to plain shorts, filter NONE).
      std::vector<std::int16_t> filtered;
      try {
        filtered = meshopt_quat_encode(t.values, r.meshopt_bits);
      } catch (const std::invalid_argument& e) {
        internal(ctx + ": meshopt_bits " + std::to_string(r.meshopt_bits) + ": " + e.what());
      }
      a["componentType"] = detail::kShort;
      a["normalized"] = true;
      bytes.resize(filtered.size() * 2);
      std::memcpy(bytes.data(), filtered.data(), bytes.size());
      return add_accessor(std::move(a), std::move(bytes), {8, detail::MeshoptFilter::Quaternion});
    }
    std::size_t element_size = 16;
    if (enc == Encoding::Float) {
      a["componentType"] = detail::kFloat;
      bytes.resize(c.size() * 4);
      std::memcpy(bytes.data(), c.data(), bytes.size());
    } else if (enc == Encoding::Int16) {
      a["componentType"] = detail::kShort;
      a["normalized"] = true;
      element_size = 8;
      bytes.resize(c.size() * 2);
      for (std::size_t i = 0; i < c.size(); ++i) {
        auto v = std::int16_t(std::clamp(std::lround(double(c[i]) * 32767.0), -32767L, 32767L));
        std::memcpy(bytes.data() + 2 * i, &v, 2);
      }
    } else {
      a["componentType"] = detail::kByte;
      a["normalized"] = true;
      element_size = 4;
      bytes.resize(c.size());
      for (std::size_t i = 0; i < c.size(); ++i) {
        auto v = std::int8_t(std::clamp(std::lround(double(c[i]) * 127.0), -127L, 127L));
        std::memcpy(bytes.data() + i, &v, 1);
      }
    }
    return add_accessor(std::move(a), std::move(bytes), animation_storage(element_size));
  }

  // A non-rotation output copied element-exact, tightly packed and densified.
  int copy_output(int old, const std::string& ctx) {
    auto found = copied_output.find(old);
    if (found != copied_output.end()) return found->second;
    std::vector<std::uint8_t> bytes;
    std::size_t element_size = 0;
    try {
      const detail::AccessorDesc d = detail::describe_accessor(src.model, old);
      element_size = detail::element_size(d);
      bytes = detail::gather(d);
    } catch (const detail::AccessorError& e) {
      internal(ctx + ": accessor " + std::to_string(old) + ": " + e.what());
    }
    json a = src.json["accessors"][std::size_t(old)];
    a.erase("bufferView");
    a.erase("byteOffset");
    a.erase("sparse");
    const int index = add_accessor(std::move(a), std::move(bytes), animation_storage(element_size));
    copied_output.emplace(old, index);
    return index;
  }

  void rebuild_animations() {
    json* anims = find_path(plan.j, {"animations"});
    if (!anims || !anims->is_array()) return;
    if (anims->size() != doc.animations.size() || src.skipped_channel.size() != anims->size())
      internal("the document's animations do not match its source file");
    json kept = json::array();
    for (std::size_t a = 0; a < anims->size(); ++a) {
      json& anim = (*anims)[a];
      const Animation& da = doc.animations[a];
      const json& channels = anim["channels"];
      const json& samplers = anim["samplers"];
      json out_channels = json::array(), out_samplers = json::array();
      std::map<std::tuple<long long, int, int, std::string>, int> sampler_index;
      auto sampler = [&](long long s, int in, int out, const std::string& interp) {
        auto key = std::make_tuple(s, in, out, interp);
        auto found = sampler_index.find(key);
        if (found != sampler_index.end()) return found->second;
        json o = samplers[std::size_t(s)];
        o["input"] = in;
        o["output"] = out;
        o["interpolation"] = interp;
        out_samplers.push_back(std::move(o));
        return sampler_index[key] = int(out_samplers.size() - 1);
      };
      for (std::size_t c = 0; c < channels.size(); ++c) {
        json ch = channels[c];
        const long long s = ch.value("sampler", -1LL);
        const std::string ctx = "animation " + std::to_string(a) + " channel " + std::to_string(c);
        if (src.skipped_channel[a][c]) {
          const json& old = samplers[std::size_t(s)];
          auto remap = [&](const char* k) {
            long long i = old.value(k, -1LL);
            return i >= 0 && std::size_t(i) < accessor_map.size() ? accessor_map[std::size_t(i)]
                                                                  : -1;
          };
          ch["sampler"] = sampler(s, remap("input"), remap("output"),
                                  old.value("interpolation", std::string("LINEAR")));
          out_channels.push_back(std::move(ch));
          continue;
        }
        auto rot = std::find_if(da.rotations.begin(), da.rotations.end(),
                                [&](const RotationChannel& r) { return r.channel == int(c); });
        if (rot != da.rotations.end()) {
          if (rot->remove) continue;
          const int in = add_times(rot->track.times, ctx);
          const int out = add_rotation_output(*rot, ctx);
          ch["sampler"] = sampler(s, in, out, to_string(rot->track.interpolation));
          out_channels.push_back(std::move(ch));
          continue;
        }
        auto info = std::find_if(da.channels.begin(), da.channels.end(),
                                 [&](const ChannelInfo& i) { return i.channel == int(c); });
        if (info == da.channels.end()) internal(ctx + " is missing from the document");
        const int in = add_times(src.sampler_times[a][std::size_t(s)], ctx);
        const int out = copy_output(info->output_accessor, ctx);
        ch["sampler"] = sampler(s, in, out, to_string(info->interpolation));
        out_channels.push_back(std::move(ch));
      }
      if (out_channels.empty()) continue;  // an animation needs a channel: drop it
      anim["channels"] = std::move(out_channels);
      anim["samplers"] = std::move(out_samplers);
      kept.push_back(std::move(anim));
    }
    if (kept.empty())
      plan.j.erase("animations");
    else
      *anims = std::move(kept);
  }

  // A .glb holds every image it can in its BIN chunk (external files and data: URIs, which in a
  // GLB the validator warns about), tagged with the type its bytes are; a .gltf keeps data: URIs
  // and takes external files along. An image of unknown type stays a file (or URI) as it was.
  void handle_images() {
    json* images = find_path(plan.j, {"images"});
    if (!images || !images->is_array()) return;
    for (json& image : *images) {
      if (!image.is_object() || !image.contains("uri") || !image["uri"].is_string()) continue;
      const std::string uri = image["uri"].get<std::string>();
      const fs::path from = is_data_uri(uri) ? fs::path() : src.base_dir / uri_decode(uri);
      if (target == Target::Gltf) {
        if (!is_data_uri(uri)) plan.copies.push_back({from, uri});
        continue;
      }
      std::vector<std::uint8_t> bytes;
      std::string named;  // the type the file name or the data: URI gives
      if (is_data_uri(uri)) {
        std::optional<detail::DataUri> d = detail::parse_data_uri(uri);
        if (!d) continue;  // not base64: left as written
        bytes = std::move(d->bytes);
        named = d->mime;
      } else {
        bytes = read_file(from, out_name);
        named = detail::mime_for_uri(uri);
      }
      std::string mime = detail::sniff_mime(bytes);
      if (mime.empty()) mime = image.value("mimeType", named);
      if (mime.empty() || mime == "application/octet-stream") {
        if (!is_data_uri(uri)) plan.copies.push_back({from, uri});  // beside the .glb
        continue;
      }
      image["bufferView"] = new_view(std::move(bytes));
      image["mimeType"] = mime;
      image.erase("uri");
    }
  }

  // Old references outside animations -> new indices. Runs before anything stores a NEW index
  // outside animations (handle_images): a new view index is not an old one, and remapping it as
  // one would point an embedded image at whatever old view had that number.
  void renumber() {
    json& j = plan.j;
    auto remap_acc = [&](json& v) {
      long long i = v.get<long long>();
      if (i >= 0 && std::size_t(i) < accessor_map.size() && accessor_map[std::size_t(i)] >= 0)
        v = accessor_map[std::size_t(i)];
    };
    auto remap_view = [&](json& v) {
      long long i = v.get<long long>();
      if (i >= 0 && std::size_t(i) < view_map.size() && view_map[std::size_t(i)] >= 0)
        v = view_map[std::size_t(i)];
    };
    for_each_accessor_ref(j, remap_acc);
    for_each_view_ref_outside_accessors(j, remap_view);

    json accessors = json::array();
    for (std::size_t i = 0; i < old_accessor_count; ++i)
      if (accessor_map[i] >= 0) {
        json a = j["accessors"][i];
        for_each_view_ref_of_accessor(a, remap_view);
        accessors.push_back(std::move(a));
      }
    for (json& a : new_accessors) accessors.push_back(std::move(a));
    if (accessors.empty())
      j.erase("accessors");
    else
      j["accessors"] = std::move(accessors);
  }

  void pack() {
    json& j = plan.j;
    // Buffer 0 of the output: kept views copied in (normal mode), or the old buffer 0 grown.
    // Compressed views (EXT_meshopt_compression) keep their compressed bytes in buffer 0 and
    // point their parent range into one fallback buffer without data, as gltfpack -cc does:
    // real fallback data would more than double the animation bytes this option exists to
    // shrink, and the extension is then required (its rules: a fallback buffer without a uri
    // that is not the GLB chunk makes the extension required).
    std::vector<std::uint8_t>& bin = plan.bin;
    json views = json::array();
    const json& old_views = source_array("bufferViews");
    const json& old_buffers = source_array("buffers");
    const std::size_t fallback_index = safe ? std::max<std::size_t>(old_buffers.size(), 1) : 1;
    std::size_t fallback_length = 0;
    std::size_t compressed_views = 0;
    auto put_compressed = [&](json& v, std::span<const std::uint8_t> compressed) {
      while (bin.size() % 4) bin.push_back(0);
      json& e = v["extensions"][detail::kMeshoptExtension];
      e["buffer"] = 0;
      e["byteOffset"] = bin.size();
      e["byteLength"] = compressed.size();
      bin.insert(bin.end(), compressed.begin(), compressed.end());
      // The parent range in the fallback buffer keeps its offset's remainder mod 4.
      const std::size_t mod = v.value("byteOffset", std::size_t(0)) % 4;
      while (fallback_length % 4 != mod) ++fallback_length;
      v["buffer"] = fallback_index;
      v["byteOffset"] = fallback_length;
      fallback_length += v["byteLength"].get<std::size_t>();
      ++compressed_views;
    };
    // The output buffer is reserved once at its largest size (untouched pages of a large
    // allocation cost no memory), so it is not copied as it grows.
    std::size_t most = 0;
    for (const NewView& nv : new_views) most += nv.bytes.size() + 3;
    if (safe && !src.model.buffers.empty()) most += src.model.buffers[0].data.size();
    for (const auto& b : src.model.buffers)
      if (!safe) most += b.data.size() + 3 * old_view_count;
    bin.reserve(most);
    if (safe) {
      if (!src.model.buffers.empty()) {
        if (!src.placeholder_buffers.empty() && src.placeholder_buffers[0])
          internal(
              "buffer 0 is an EXT_meshopt_compression fallback without data, and an "
              "extension this writer does not know keeps every buffer in place");
        bin.assign(src.model.buffers[0].data.begin(), src.model.buffers[0].data.end());
      }
      for (std::size_t i = 0; i < old_view_count; ++i) {
        views.push_back(old_views[i]);
        if (detail::meshopt_extension(old_views[i])) ++compressed_views;
      }
    } else {
      std::vector<std::size_t> lengths;
      for (const json& b : old_buffers) lengths.push_back(b.value("byteLength", std::size_t(0)));
      for (std::size_t i = 0; i < old_view_count; ++i) {
        if (view_map[i] < 0) continue;
        json v = old_views[i];
        if (detail::meshopt_extension(v)) {
          // Copied through still compressed (mesh data, data of channels rotclean skips).
          try {
            const detail::MeshoptView m = detail::parse_meshopt_view(v, lengths);
            const std::vector<unsigned char>& data = src.model.buffers.at(m.buffer).data;
            if (m.byte_offset > data.size() || m.byte_length > data.size() - m.byte_offset)
              internal("bufferView " + std::to_string(i) + ": compressed data outside its buffer");
            put_compressed(
                v, std::span<const std::uint8_t>(data.data() + m.byte_offset, m.byte_length));
          } catch (const detail::MeshoptError& e) {
            internal("bufferView " + std::to_string(i) + ": " + e.what());
          }
          views.push_back(std::move(v));
          continue;
        }
        std::span<const std::uint8_t> bytes;
        try {
          bytes = detail::view_bytes(src.model, int(i));
        } catch (const detail::AccessorError& e) {
          internal(e.what());
        }
        // Keep the offset's remainder mod 4: accessor alignment inside the view stays valid.
        const std::size_t mod = v.value("byteOffset", std::size_t(0)) % 4;
        while (bin.size() % 4 != mod) bin.push_back(0);
        v["buffer"] = 0;
        if (bin.size() == 0)
          v.erase("byteOffset");
        else
          v["byteOffset"] = bin.size();
        bin.insert(bin.end(), bytes.begin(), bytes.end());
        views.push_back(std::move(v));
      }
    }
    auto put_plain = [&](std::span<const std::uint8_t> bytes) {
      while (bin.size() % 4) bin.push_back(0);
      json v = {{"buffer", 0}, {"byteLength", bytes.size()}};
      if (!bin.empty()) v["byteOffset"] = bin.size();
      bin.insert(bin.end(), bytes.begin(), bytes.end());
      views.push_back(std::move(v));
    };
    for (NewView& nv : new_views) {
      const std::vector<std::uint8_t>& bytes = nv.bytes;
      if (nv.meshopt_stride > 0) {
        std::vector<std::uint8_t> compressed;
        try {
          compressed = detail::meshopt_encode_attributes(bytes, nv.meshopt_stride);
        } catch (const detail::MeshoptError& e) {
          internal(e.what());
        }
        // A stream pays a header and a tail: a view it does not make smaller is stored plain,
        // as the bytes a player reads after decoding (a filtered view's decoded shorts).
        if (compressed.size() >= bytes.size()) {
          put_plain(detail::meshopt_unfiltered(bytes, nv.meshopt_stride, nv.filter));
          continue;
        }
        json e = {{"buffer", 0},
                  {"byteLength", compressed.size()},
                  {"byteStride", nv.meshopt_stride},
                  {"count", bytes.size() / nv.meshopt_stride},
                  {"mode", "ATTRIBUTES"}};
        if (nv.filter != detail::MeshoptFilter::None) e["filter"] = detail::to_string(nv.filter);
        json v = {{"buffer", fallback_index}, {"byteLength", bytes.size()}};
        v["extensions"][detail::kMeshoptExtension] = std::move(e);
        put_compressed(v, compressed);
        views.push_back(std::move(v));
        std::vector<std::uint8_t>().swap(nv.bytes);  // in the buffer now
        continue;
      }
      put_plain(bytes);
      std::vector<std::uint8_t>().swap(nv.bytes);
    }
    if (views.empty())
      j.erase("bufferViews");
    else
      j["bufferViews"] = std::move(views);

    // Buffers.
    json buffers = json::array();
    if (!bin.empty()) {
      json b0 = old_buffers.empty() ? json::object() : old_buffers[0];
      b0.erase("uri");
      if (json* ext = find_path(b0, {"extensions"}); ext && ext->is_object()) {
        ext->erase(detail::kMeshoptExtension);  // buffer 0 holds real data now
        if (ext->empty()) b0.erase("extensions");
      }
      b0["byteLength"] = bin.size();
      if (target == Target::Gltf) b0["uri"] = "";  // set by the caller
      buffers.push_back(std::move(b0));
    }
    if (safe) {
      for (std::size_t i = 1; i < old_buffers.size(); ++i) {
        json b = old_buffers[i];
        const std::string uri = b.value("uri", std::string());
        if (i < src.placeholder_buffers.size() && src.placeholder_buffers[i])
          b.erase("uri");  // a fallback rotclean never loaded: stays a placeholder
        else if (target == Target::Glb && !uri.empty() && !is_data_uri(uri))
          b["uri"] = "data:application/octet-stream;base64," +
                     detail::base64_encode(src.model.buffers[i].data);
        else if (target == Target::Gltf && !uri.empty() && !is_data_uri(uri))
          plan.copies.push_back({src.base_dir / uri_decode(uri), uri});
        buffers.push_back(std::move(b));
      }
      if (bin.empty() && !old_buffers.empty()) internal("safe mode lost buffer 0");
    }
    if (fallback_length > 0) {
      if (buffers.size() != fallback_index) internal("the fallback buffer lost its place");
      json fb = {{"byteLength", fallback_length}};
      fb["extensions"][detail::kMeshoptExtension] = {{"fallback", true}};
      buffers.push_back(std::move(fb));
    }
    if (buffers.empty())
      j.erase("buffers");
    else
      j["buffers"] = std::move(buffers);
    declare_meshopt(compressed_views > 0);
  }

  // EXT_meshopt_compression in extensionsUsed and extensionsRequired exactly when some view is
  // compressed (required: the fallback buffers hold no data).
  void declare_meshopt(bool used) {
    json& j = plan.j;
    for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
      json* list = find_path(j, {key});
      if (list && !list->is_array()) continue;  // not ours to repair
      if (used) {
        if (!list) list = &(j[key] = json::array());
        if (std::find(list->begin(), list->end(), detail::kMeshoptExtension) == list->end())
          list->push_back(detail::kMeshoptExtension);
      } else if (list) {
        list->erase(std::remove(list->begin(), list->end(), detail::kMeshoptExtension),
                    list->end());
        if (list->empty()) j.erase(key);
      }
    }
  }

  Plan run() {
    plan.j = src.json;
    decide_mode();
    mark();
    rebuild_animations();
    renumber();
    handle_images();
    pack();
    return std::move(plan);
  }
};

Plan make_plan(const Document& doc, Target target, const std::string& out_name,
               const WriteOptions& options) {
  if (!doc.source) throw OutputError(out_name + ": the document has no source file to write from");
  Builder b(doc, *doc.source, target, out_name, options);
  try {
    return b.run();
  } catch (const nlohmann::json::exception& e) {
    throw OutputError(out_name + ": cannot write: " + e.what());
  }
}

std::string dump(const json& j, int indent, const std::string& out_name) {
  try {
    return j.dump(indent);
  } catch (const std::exception& e) {
    throw OutputError(out_name + ": cannot serialize the JSON: " + e.what());
  }
}

// ---- atomic file output -------------------------------------------------------------------

// Temporary files written so far; removed unless committed.
struct Transaction {
  struct Entry {
    fs::path temp, final;
  };
  std::vector<Entry> entries;
  std::string out_name;
  bool done = false;

  ~Transaction() {
    if (done) return;
    std::error_code ec;
    for (const Entry& e : entries) fs::remove(e.temp, ec);
  }

  [[noreturn]] void fail(const fs::path& p, const std::string& what, int err) {
    throw OutputError(out_name + ": cannot write " + p.string() + ": " + what +
                      (err ? std::string(" (") + std::strerror(err) + ")" : ""));
  }

  void add(const fs::path& final, std::span<const std::uint8_t> bytes) {
    const std::span<const std::uint8_t> one[1] = {bytes};
    add(final, one);
  }

  // A new, empty hidden file beside `final` (".NAME<tag>XXXXXX"), open; its path in `made`.
  int create_beside(const fs::path& final, const char* tag, fs::path& made) {
    const fs::path dir = final.parent_path().empty() ? fs::path(".") : final.parent_path();
    std::string tmpl = (dir / ("." + final.filename().string() + tag + "XXXXXX")).string();
    std::vector<char> name(tmpl.begin(), tmpl.end());
    name.push_back('\0');
    const int fd = ::mkstemp(name.data());
    if (fd < 0) fail(final, "cannot create a file in " + dir.string(), errno);
    made = name.data();
    return fd;
  }

  // The file `final` made of `pieces`, one after the other.
  void add(const fs::path& final, std::span<const std::span<const std::uint8_t>> pieces) {
    fs::path temp;
    const int fd = create_beside(final, ".rotclean-", temp);
    entries.push_back({temp, final});
    ::fchmod(fd, 0644);
    for (std::span<const std::uint8_t> bytes : pieces) {
      const std::uint8_t* p = bytes.data();
      std::size_t left = bytes.size();
      while (left > 0) {
        const ssize_t n = ::write(fd, p, left);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
          const int err = n < 0 ? errno : ENOSPC;
          ::close(fd);
          fail(final, "write failed", err);
        }
        p += n;
        left -= std::size_t(n);
      }
    }
    if (::fsync(fd) != 0) {
      const int err = errno;
      ::close(fd);
      fail(final, "fsync failed", err);
    }
    if (::close(fd) != 0) fail(final, "close failed", errno);
  }

  // Renames every temporary file into place; the last one added (the .gltf or .glb that
  // references the others) is renamed last. Several files cannot be replaced in one step, so an
  // existing main file is first moved aside (to a hidden name beside it, removed at the end): a
  // kill between the renames then leaves no main file rather than an old .gltf reading a new
  // .bin, and the old file survives under the hidden name.
  void commit() {
    fs::path aside;
    std::error_code ec;
    if (entries.size() > 1 && fs::exists(entries.back().final, ec)) {
      const fs::path& main = entries.back().final;
      ::close(create_beside(main, ".rotclean-old-", aside));
      if (::rename(main.c_str(), aside.c_str()) != 0) {
        const int err = errno;
        fs::remove(aside, ec);
        fail(main, "rename failed", err);
      }
    }
    for (const Entry& e : entries)
      if (::rename(e.temp.c_str(), e.final.c_str()) != 0) {
        const int err = errno;
        if (!aside.empty()) ::rename(aside.c_str(), entries.back().final.c_str());  // put it back
        fail(e.final, "rename failed", err);
      }
    done = true;
    if (!aside.empty()) fs::remove(aside, ec);
    const fs::path dir = entries.empty() || entries.back().final.parent_path().empty()
                             ? fs::path(".")
                             : entries.back().final.parent_path();
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
    if (fd >= 0) {
      ::fsync(fd);
      ::close(fd);
    }
  }
};

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace

std::vector<std::uint8_t> write_glb_to_memory(const Document& doc, const WriteOptions& options) {
  Plan plan = make_plan(doc, Target::Glb, "(memory)", options);
  try {
    return detail::make_glb(dump(plan.j, -1, "(memory)"), plan.bin, !plan.bin.empty());
  } catch (const detail::GlbError& e) {
    throw OutputError(std::string("(memory): ") + e.what());
  }
}

void write(const Document& doc, const fs::path& out, const WriteOptions& options) {
  const std::string name = out.string();
  const std::string ext = lower_extension(out);
  if (ext != ".glb" && ext != ".gltf")
    throw UsageError(name + ": the output must end in .glb or .gltf");
  std::error_code ec;
  const fs::path dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  if (!fs::is_directory(dir, ec))
    throw OutputError(name + ": the folder " + dir.string() + " does not exist");
  if (fs::is_directory(out, ec)) throw OutputError(name + ": is a folder");

  Transaction tx;
  tx.out_name = name;
  if (ext == ".glb") {
    Plan plan = make_plan(doc, Target::Glb, name, options);
    // Header and JSON, the buffer as it is, its padding: the buffer is not copied again.
    detail::GlbFrame frame;
    try {
      frame = detail::glb_frame(dump(plan.j, -1, name), plan.bin.size(), !plan.bin.empty());
    } catch (const detail::GlbError& e) {
      throw OutputError(name + ": " + e.what());
    }
    const std::uint8_t zeros[4] = {0, 0, 0, 0};
    const std::span<const std::uint8_t> pieces[3] = {
        frame.head, plan.bin, {zeros, frame.tail_zeros}};
    // Files the GLB could not embed (images of unknown type) go beside it.
    for (const FileCopy& c : plan.copies) {
      const fs::path to = dir / uri_decode(c.uri);
      if (fs::exists(to, ec) && fs::equivalent(to, c.from, ec)) continue;
      fs::create_directories(to.parent_path(), ec);
      tx.add(to, read_file(c.from, name));
    }
    tx.add(out, pieces);
    tx.commit();
    return;
  }

  Plan plan = make_plan(doc, Target::Gltf, name, options);
  fs::path bin_path = out;
  bin_path.replace_extension(".bin");
  if (plan.j.contains("buffers") && !plan.bin.empty())
    plan.j["buffers"][0]["uri"] = detail::uri_encode(bin_path.filename().string());
  for (FileCopy& c : plan.copies) {
    fs::path rel = fs::path(uri_decode(c.uri)).lexically_normal();
    if (rel.is_absolute() || rel.empty() || *rel.begin() == "..") {
      // A URI that leaves the folder: put the file beside the output instead.
      rel = rel.filename();
      const std::string new_uri = detail::uri_encode(rel.string());
      for (const char* key : {"images", "buffers"})
        if (json* arr = find_path(plan.j, {key}); arr && arr->is_array())
          for (json& o : *arr)
            if (o.is_object() && o.value("uri", std::string()) == c.uri) o["uri"] = new_uri;
      c.uri = new_uri;
    }
    const fs::path to = dir / rel;
    if (fs::exists(to, ec) && fs::equivalent(to, c.from, ec)) continue;  // already there
    fs::create_directories(to.parent_path(), ec);
    tx.add(to, read_file(c.from, name));
  }
  if (!plan.bin.empty()) tx.add(bin_path, plan.bin);
  const std::string text = dump(plan.j, 2, name);
  tx.add(out, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                            text.size()));
  tx.commit();
}

}  // namespace rotclean
