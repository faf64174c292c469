// The loader (gltf_io.hpp): GLB container and JSON checked by us, structure and buffers parsed by
// tinygltf (configured never to touch images), then every part the pipeline uses validated and
// decoded into a Document. Malformed input throws InputError("<file>: <problem>"); repairable
// rule breaks are repaired with a warning and counted in doc.repairs (refused when strict).
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>

#include "accessor.hpp"
#include "glb.hpp"
#include "gltf_accessor.hpp"
#include "gltf_limits.hpp"
#include "gltf_meshopt.hpp"
#include "gltf_pointer.hpp"
#include "gltf_uri.hpp"
#include "gltf_validate.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/quat.hpp"
#include "source_file.hpp"

namespace rotclean {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// ---- tinygltf callbacks -------------------------------------------------------------------

struct FsContext {
  std::string base;     // absolute base folder, as tinygltf joins it
  std::string missing;  // the last external file that was looked for and not found
};

bool file_exists(const std::string& path, void* user) {
  auto* ctx = static_cast<FsContext*>(user);
  // tinygltf also searches the current folder; external files resolve against base_dir only.
  if (path.compare(0, ctx->base.size(), ctx->base) != 0) return false;
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return true;
  ctx->missing = path;
  return false;
}

std::string expand_path(const std::string& path, void*) { return path; }

bool read_whole_file(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                     void*) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (err) *err += std::strerror(errno);
    return false;
  }
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size < 0) return false;
  out->resize(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(out->data()), size);
  return static_cast<bool>(in);
}

bool write_whole_file(std::string*, const std::string&, const std::vector<unsigned char>&, void*) {
  return false;  // the loader never writes
}

// Images stay raw bytes: nothing is decoded.
bool keep_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                const unsigned char*, int, void*) {
  return true;
}

std::string first_line(const std::string& s) {
  std::string line = s.substr(0, s.find('\n'));
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

// ---- the loader ---------------------------------------------------------------------------

struct Loader {
  std::string name;
  LoadOptions options;
  SourceFile& src;
  Document& doc;
  std::set<int> stride_checked;
  std::set<int> decoded_views;               // EXT_meshopt_compression views already decoded
  std::map<int, std::vector<float>> inputs;  // input accessor -> repaired times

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

  void precheck_json() {
    const json& j = src.json;
    if (!j.is_object()) fail("broken JSON: the top level is not an object");
    check([&] { detail::check_asset(j); });
    // KHR_meshopt_compression (the Khronos successor) uses bitstream versions Debian's
    // libmeshoptimizer 0.18 cannot decode; its fallback buffers usually hold no data, which
    // tinygltf would fill with unrelated GLB bytes: refuse rather than read garbage.
    auto req = j.find("extensionsRequired");
    if (req != j.end() && req->is_array())
      for (const json& e : *req)
        if (e == "KHR_meshopt_compression")
          fail(
              "requires extension KHR_meshopt_compression, which rotclean cannot read (it "
              "reads EXT_meshopt_compression: gltfpack -cc writes it unless given -ce khr)");
    const json& buffers = array("buffers");
    const json& views = array("bufferViews");
    for (std::size_t i = 0; i < buffers.size(); ++i)
      if (!buffers[i].is_object()) fail("buffer " + std::to_string(i) + " is not an object");
    std::vector<std::size_t> buffer_lengths;
    for (const json& b : buffers) {
      long long blen = -1;
      get_index(b, "byteLength", blen);
      buffer_lengths.push_back(blen < 0 ? 0 : std::size_t(blen));
    }
    for (std::size_t i = 0; i < views.size(); ++i) {
      const json& v = views[i];
      if (!v.is_object()) fail("bufferView " + std::to_string(i) + " is not an object");
      long long b = -1, off = 0, len = -1;
      get_index(v, "buffer", b);
      get_index(v, "byteOffset", off);
      get_index(v, "byteLength", len);
      if (b < 0 || std::size_t(b) >= buffers.size())
        fail("bufferView " + std::to_string(i) + " refers to buffer " + std::to_string(b) +
             ", which does not exist");
      long long blen = -1;
      get_index(buffers[std::size_t(b)], "byteLength", blen);
      if (off < 0 || len < 1 || blen < 0 || off > blen || len > blen - off)
        fail("bufferView " + std::to_string(i) + " (byteOffset " + std::to_string(off) +
             ", byteLength " + std::to_string(len) + ") is outside buffer " + std::to_string(b) +
             " (byteLength " + std::to_string(blen) + ")");
      if (detail::meshopt_extension(v)) {
        // Every compressed view is checked (cheap, JSON only); only animation data is decoded.
        const json* e = detail::meshopt_extension(v);
        long long from = -1;
        if (e->is_object() && get_index(*e, "buffer", from) && from >= 0 &&
            std::size_t(from) < buffers.size() && detail::is_fallback_buffer(buffers[from]))
          fail("bufferView " + std::to_string(i) +
               ": EXT_meshopt_compression takes its data from buffer " + std::to_string(from) +
               ", a fallback buffer (which holds no compressed data)");
        try {
          detail::parse_meshopt_view(v, buffer_lengths);
        } catch (const detail::MeshoptError& e) {
          fail("bufferView " + std::to_string(i) + ": " + e.what());
        }
      }
    }
    const json& images = array("images");
    for (std::size_t i = 0; i < images.size(); ++i) {
      long long v = 0;
      if (images[i].is_object() && get_index(images[i], "bufferView", v) &&
          (v < 0 || std::size_t(v) >= views.size()))
        fail("image " + std::to_string(i) + " refers to bufferView " + std::to_string(v) +
             ", which does not exist");
    }
    const json& accessors = array("accessors");
    for (std::size_t i = 0; i < accessors.size(); ++i) {
      long long v = 0;
      if (accessors[i].is_object() && get_index(accessors[i], "bufferView", v) &&
          (v < 0 || std::size_t(v) >= views.size()))
        fail("accessor " + std::to_string(i) + " refers to bufferView " + std::to_string(v) +
             ", which does not exist");
    }
  }

  // Buffers tinygltf must not load: EXT_meshopt_compression fallback buffers (tagged, or with no
  // uri and referenced by compressed views), which may have no data at all. rotclean decodes the
  // compressed data instead and never reads them.
  std::vector<bool> placeholder_buffers(bool glb) const {
    const json& buffers = array("buffers");
    std::vector<bool> hide(buffers.size(), false);
    for (std::size_t i = 0; i < buffers.size(); ++i)
      hide[i] = detail::is_fallback_buffer(buffers[i]);
    for (const json& v : array("bufferViews")) {
      if (!detail::meshopt_extension(v)) continue;
      const std::size_t b = v["buffer"].get<std::size_t>();
      if (!buffers[b].contains("uri") && !(glb && b == 0)) hide[b] = true;
    }
    return hide;
  }

  // The JSON tinygltf parses: the file's, with what it must not see replaced (the writer uses
  // the original JSON anyway). False when nothing needed replacing.
  bool sanitize_for_tinygltf(std::string& out, bool glb) {
    json copy;
    bool changed = hide_draco_indices(copy);
    src.placeholder_buffers = placeholder_buffers(glb);
    for (std::size_t i = 0; i < src.placeholder_buffers.size(); ++i) {
      if (!src.placeholder_buffers[i]) continue;
      if (!changed) copy = src.json;
      changed = true;
      // One byte of data: tinygltf wants a uri and a matching length.
      copy["buffers"][i] = {{"byteLength", 1},
                            {"uri", "data:application/octet-stream;base64,AA=="}};
    }
    if (changed) out = copy.dump();
    return changed;
  }

  bool hide_draco_indices(json& copy) const {
    const json* meshes = &array("meshes");
    bool changed = false;
    for (std::size_t m = 0; m < meshes->size(); ++m) {
      const json& mesh = (*meshes)[m];
      if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array())
        continue;
      for (std::size_t p = 0; p < mesh["primitives"].size(); ++p) {
        const json& prim = mesh["primitives"][p];
        if (!prim.is_object() || !prim.contains("indices") || !prim.contains("extensions") ||
            !prim["extensions"].is_object() ||
            !prim["extensions"].contains("KHR_draco_mesh_compression"))
          continue;
        if (!changed) copy = src.json;
        changed = true;
        copy["meshes"][m]["primitives"][p].erase("indices");
      }
    }
    return changed;
  }

  void parse(std::span<const std::uint8_t> bytes, bool glb) {
    std::string_view text;
    std::optional<std::span<const std::uint8_t>> bin;
    if (glb) {
      try {
        detail::GlbParts parts = detail::parse_glb(bytes);
        text = parts.json;
        bin = parts.bin;
      } catch (const detail::GlbError& e) {
        fail(e.what());
      }
    } else {
      text = std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    }
    // Some exporters pad the JSON chunk with NULs instead of spaces.
    while (!text.empty() && (text.back() == '\0' || text.back() == ' ')) text.remove_suffix(1);
    // Nesting and size are bounded before anything recursive (or big) is built from the text.
    detail::JsonShape shape;
    check([&] { shape = detail::scan_json(text, bytes.size()); });
    try {
      src.json = json::parse(text);
    } catch (const std::exception& e) {
      fail(std::string("broken JSON: ") + e.what());
    }
    check([&] { detail::check_model_cost(src.json, shape, bytes.size()); });
    precheck_json();
    check([&] {
      detail::check_channel_targets(src.json);
      detail::check_node_transforms(src.json);
    });

    // tinygltf 2.7 refuses primitive indices without a bufferView, which is exactly what
    // KHR_draco_mesh_compression primitives have: hide those from it (the writer uses the
    // original JSON anyway).
    // EXT_meshopt_compression fallback buffers may hold no data: hidden too.
    std::string sanitized;
    if (sanitize_for_tinygltf(sanitized, glb)) text = sanitized;

    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(&keep_image, nullptr);
    FsContext ctx;
    std::error_code ec;
    fs::path base = fs::absolute(src.base_dir.empty() ? fs::path(".") : src.base_dir, ec);
    ctx.base = base.lexically_normal().string();
    while (ctx.base.size() > 1 && ctx.base.back() == '/') ctx.base.pop_back();
    loader.SetFsCallbacks({&file_exists, &expand_path, &read_whole_file, &write_whole_file, &ctx});
    std::string err, warn;
    bool ok = false;
    try {
      if (glb) {
        // tinygltf re-checks the container; hand it the canonical form of what we validated.
        std::vector<std::uint8_t> canonical = detail::make_glb(
            text, bin ? *bin : std::span<const std::uint8_t>{}, bin && !bin->empty());
        ok = loader.LoadBinaryFromMemory(&src.model, &err, &warn, canonical.data(),
                                         static_cast<unsigned>(canonical.size()), ctx.base);
      } else {
        ok = loader.LoadASCIIFromString(&src.model, &err, &warn, text.data(),
                                        static_cast<unsigned>(text.size()), ctx.base);
      }
    } catch (const std::exception& e) {
      fail(std::string("cannot parse: ") + e.what());
    }
    if (!ok) {
      if (!ctx.missing.empty()) fail("missing external file '" + ctx.missing + "'");
      fail(first_line(err.empty() ? std::string("tinygltf could not parse the file") : err));
    }
    const json& buffers = array("buffers");
    if (src.model.buffers.size() != buffers.size()) fail("tinygltf lost buffers");
    for (std::size_t i = 0; i < buffers.size(); ++i) {
      if (src.placeholder_buffers[i]) continue;  // a 1-byte stand-in, never read
      long long blen = 0;
      get_index(buffers[i], "byteLength", blen);
      if (src.model.buffers[i].data.size() < std::size_t(blen))
        fail("buffer " + std::to_string(i) + " holds " +
             std::to_string(src.model.buffers[i].data.size()) +
             " bytes, less than its byteLength " + std::to_string(blen));
    }
    std::size_t file_bytes = bytes.size();
    for (const tinygltf::Buffer& b : src.model.buffers) file_bytes += b.data.size();
    check([&] { detail::check_animation_cost(src.json, src.model, file_bytes); });
    // External images are not loaded by tinygltf; the writer needs them: check they exist.
    for (const tinygltf::Image& image : src.model.images) {
      if (image.bufferView >= 0 || image.uri.empty() || detail::is_data_uri(image.uri)) continue;
      fs::path p = base / detail::uri_decode(image.uri);
      if (!fs::is_regular_file(p, ec)) fail("missing external file '" + p.string() + "'");
    }
  }

  // ---- structure ----

  void load_nodes() {
    const auto& nodes = src.model.nodes;
    doc.nodes.resize(nodes.size());
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const tinygltf::Node& n = nodes[i];
      Node& out = doc.nodes[i];
      out.name = n.name;
      for (int c : n.children) {
        if (c < 0 || std::size_t(c) >= nodes.size())
          fail("node " + std::to_string(i) + " has child " + std::to_string(c) +
               ", which does not exist");
        if (std::size_t(c) == i) fail("node " + std::to_string(i) + " is its own child (cycle)");
        Node& child = doc.nodes[std::size_t(c)];
        if (child.parent >= 0)
          fail("node " + std::to_string(c) + " has two parents (nodes " +
               std::to_string(child.parent) + " and " + std::to_string(i) + ")");
        child.parent = int(i);
        out.children.push_back(c);
      }
      if (n.matrix.size() == 16) {
        out.has_matrix = true;
        float* m = &out.matrix[0][0];  // glm and glTF are both column-major
        for (int k = 0; k < 16; ++k) m[k] = float(n.matrix[std::size_t(k)]);
      }
      if (n.translation.size() == 3)
        out.translation =
            glm::vec3(float(n.translation[0]), float(n.translation[1]), float(n.translation[2]));
      if (n.rotation.size() == 4)
        out.rotation = quat_from_xyzw(float(n.rotation[0]), float(n.rotation[1]),
                                      float(n.rotation[2]), float(n.rotation[3]));
      if (n.scale.size() == 3)
        out.scale = glm::vec3(float(n.scale[0]), float(n.scale[1]), float(n.scale[2]));
    }
    // One parent each (above); no cycle, checked in one pass (a long chain costs linear time).
    check([&] { detail::check_hierarchy(doc.nodes); });
    for (std::size_t s = 0; s < src.model.skins.size(); ++s) {
      const tinygltf::Skin& skin = src.model.skins[s];
      Skin out;
      out.name = skin.name;
      for (int j : skin.joints) {
        if (j < 0 || std::size_t(j) >= doc.nodes.size())
          fail("skin " + std::to_string(s) + " lists joint " + std::to_string(j) +
               ", which does not exist");
        out.joints.push_back(j);
        doc.nodes[std::size_t(j)].is_joint = true;
      }
      doc.skins.push_back(std::move(out));
    }
  }

  // ---- accessors ----

  std::string where(std::size_t a, std::size_t s) const {
    std::string w = "animation " + std::to_string(a);
    const std::string& n = src.model.animations[a].name;
    // A name is capped in messages: a 50 MB name must not make a 50 MB error line.
    if (!n.empty()) w += " '" + (n.size() > 64 ? n.substr(0, 60) + "..." : n) + "'";
    return w + " sampler " + std::to_string(s);
  }

  // Replaces the bytes of compressed bufferView `view` in src.model by its decoded data (an
  // extra tinygltf buffer), so that every accessor reader sees plain bytes.
  void decode_view(int view, const std::string& ctx) {
    const json& views = array("bufferViews");
    if (view < 0 || std::size_t(view) >= views.size() || decoded_views.count(view)) return;
    const json& v = views[std::size_t(view)];
    if (!detail::meshopt_extension(v)) return;
    decoded_views.insert(view);
    const std::string vctx = ctx + ": bufferView " + std::to_string(view);
    try {
      std::vector<std::size_t> lengths;
      for (const tinygltf::Buffer& b : src.model.buffers) lengths.push_back(b.data.size());
      const detail::MeshoptView m = detail::parse_meshopt_view(v, lengths);
      const std::vector<unsigned char>& data = src.model.buffers[m.buffer].data;
      tinygltf::Buffer decoded;
      decoded.data = detail::meshopt_decode(
          m, std::span<const std::uint8_t>(data.data() + m.byte_offset, m.byte_length));
      if (std::size_t(view) >= src.model.bufferViews.size()) fail(vctx + " was lost by tinygltf");
      tinygltf::BufferView& tv = src.model.bufferViews[std::size_t(view)];
      tv.buffer = int(src.model.buffers.size());
      tv.byteOffset = 0;
      tv.byteLength = decoded.data.size();
      src.model.buffers.push_back(std::move(decoded));
    } catch (const detail::MeshoptError& e) {
      fail(vctx + ": " + e.what());
    }
  }

  void decode_views_of(int accessor, const std::string& ctx) {
    if (accessor < 0 || std::size_t(accessor) >= src.model.accessors.size()) return;
    const tinygltf::Accessor& a = src.model.accessors[std::size_t(accessor)];
    decode_view(a.bufferView, ctx);
    if (a.sparse.isSparse) {
      decode_view(a.sparse.indices.bufferView, ctx);
      decode_view(a.sparse.values.bufferView, ctx);
    }
  }

  detail::AccessorDesc describe(int accessor, const std::string& ctx) {
    decode_views_of(accessor, ctx);
    try {
      detail::AccessorDesc d = detail::describe_accessor(src.model, accessor);
      const tinygltf::Accessor& acc = src.model.accessors[std::size_t(accessor)];
      if (acc.bufferView >= 0 && stride_checked.insert(accessor).second) {
        const json& v = array("bufferViews").at(std::size_t(acc.bufferView));
        if (v.contains("byteStride"))
          repair(ctx + ": accessor " + std::to_string(accessor) + " is read honouring byteStride " +
                     std::to_string(d.byte_stride) + " of bufferView " +
                     std::to_string(acc.bufferView) +
                     " (animation data must be tightly packed; the output is)",
                 doc.repairs.strided_accessors);
      }
      return d;
    } catch (const detail::AccessorError& e) {
      fail(ctx + ": accessor " + std::to_string(accessor) + ": " + e.what());
    }
  }

  std::vector<float> floats(const detail::AccessorDesc& d, int accessor, const std::string& ctx) {
    try {
      return detail::decode_floats(d);
    } catch (const detail::AccessorError& e) {
      fail(ctx + ": accessor " + std::to_string(accessor) + ": " + e.what());
    }
  }

  const std::vector<float>& input_times(int accessor, const std::string& ctx) {
    auto found = inputs.find(accessor);
    if (found != inputs.end()) return found->second;
    const std::string actx = ctx + ": input accessor " + std::to_string(accessor);
    detail::AccessorDesc d = describe(accessor, ctx);
    if (d.component_type != detail::kFloat || d.components != 1 || d.normalized)
      fail(actx + " must be SCALAR float (componentType 5126), is " + std::to_string(d.components) +
           " x componentType " + std::to_string(d.component_type));
    if (d.count == 0) fail(actx + " has no keys");
    std::vector<float> t = floats(d, accessor, ctx);
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (!std::isfinite(t[i]))
        fail(actx + ": key " + std::to_string(i) + " time is " + std::to_string(t[i]));
      if (t[i] < 0.0f)
        fail(actx + ": key " + std::to_string(i) + " time " + std::to_string(t[i]) +
             " is negative");
      if (i > 0 && t[i] < t[i - 1])
        fail(actx + ": key times decrease (key " + std::to_string(i) + " at " +
             std::to_string(t[i]) + " after " + std::to_string(t[i - 1]) + ")");
    }
    const tinygltf::Accessor& acc = src.model.accessors[std::size_t(accessor)];
    const bool min_ok = acc.minValues.size() == 1 && float(acc.minValues[0]) == t.front();
    const bool max_ok = acc.maxValues.size() == 1 && float(acc.maxValues[0]) == t.back();
    if (!min_ok || !max_ok)
      repair(actx + ": " + (acc.minValues.empty() || acc.maxValues.empty() ? "missing" : "wrong") +
                 " min/max replaced by the real first and last key times",
             doc.repairs.min_max_fixed);
    std::size_t moved = 0;
    for (std::size_t i = 1; i < t.size(); ++i)
      if (t[i] <= t[i - 1]) {
        t[i] = std::nextafter(t[i - 1], std::numeric_limits<float>::infinity());
        ++moved;
      }
    if (moved)
      repair(actx + ": " + std::to_string(moved) +
                 " duplicate key time(s) moved to the next representable time (the jump is kept)",
             doc.repairs.duplicate_times, moved);
    return inputs.emplace(accessor, std::move(t)).first->second;
  }

  // ---- animations ----

  std::size_t morph_targets(int node) const {
    const tinygltf::Node& n = src.model.nodes[std::size_t(node)];
    if (n.mesh < 0 || std::size_t(n.mesh) >= src.model.meshes.size()) return 0;
    const auto& prims = src.model.meshes[std::size_t(n.mesh)].primitives;
    return prims.empty() ? 0 : prims[0].targets.size();
  }

  // The node TRS a path "pointer" target animates (nullopt for other pointers and paths; weights
  // pointers pass through too).
  std::optional<detail::NodePointer> node_pointer(const json& target, const std::string& path,
                                                  const std::string& cctx) const {
    if (path != "pointer") return std::nullopt;
    try {
      std::optional<detail::NodePointer> np = detail::channel_node_pointer(target);
      if (np && np->path == Path::Weights) return std::nullopt;
      return np;
    } catch (const detail::PointerError& e) {
      fail(cctx + ": " + e.what());
    }
  }

  void load_animations() {
    const auto& anims = src.model.animations;
    if (anims.size() != array("animations").size()) fail("tinygltf lost animations");
    src.skipped_channel.resize(anims.size());
    src.sampler_times.resize(anims.size());
    for (std::size_t a = 0; a < anims.size(); ++a) {
      const tinygltf::Animation& anim = anims[a];
      Animation out;
      out.name = anim.name;
      // Channels come from the JSON: tinygltf silently drops channels without a target node
      // (allowed by the spec, e.g. KHR_animation_pointer), which would shift the indices.
      const json& janim = array("animations")[a];
      const json* jchannels =
          janim.is_object() && janim.contains("channels") ? &janim["channels"] : nullptr;
      if (!jchannels || !jchannels->is_array())
        fail("animation " + std::to_string(a) + " has no channels array");
      src.skipped_channel[a].assign(jchannels->size(), false);
      src.sampler_times[a].resize(anim.samplers.size());
      bool any = false;
      for (std::size_t c = 0; c < jchannels->size(); ++c) {
        const json& jc = (*jchannels)[c];
        const std::string cctx = "animation " + std::to_string(a) + " channel " + std::to_string(c);
        const json* target = jc.is_object() && jc.contains("target") ? &jc["target"] : nullptr;
        if (!target || !target->is_object()) fail(cctx + " has no target");
        long long sampler_index = -1, target_node = -1;
        if (!get_index(jc, "sampler", sampler_index)) fail(cctx + " has no sampler");
        const bool has_node = get_index(*target, "node", target_node);
        std::string target_path = target->contains("path") && (*target)["path"].is_string()
                                      ? (*target)["path"].get<std::string>()
                                      : std::string();
        if (target_path.empty()) fail(cctx + " has no target path");
        if (sampler_index < 0 || std::size_t(sampler_index) >= anim.samplers.size())
          fail(cctx + " uses sampler " + std::to_string(sampler_index) + ", which does not exist");
        // KHR_animation_pointer to a node's translation, rotation or scale: read as that path
        // (marked, so the writer keeps the pointer and the report shows it). Other pointers and
        // node-less (extension) targets: not ours, passed through.
        const std::optional<detail::NodePointer> np = node_pointer(*target, target_path, cctx);
        if (np) {
          target_node = np->node;
          target_path = to_string(np->path);
        } else if (target_path == "pointer" || !has_node) {
          src.skipped_channel[a][c] = true;
          continue;
        }
        struct {
          int sampler, target_node;
          const std::string& target_path;
        } ch{int(sampler_index), int(target_node), target_path};
        if (target_node < 0 || target_node > std::numeric_limits<int>::max()) ch.target_node = -2;
        Path path;
        if (ch.target_path == "rotation")
          path = Path::Rotation;
        else if (ch.target_path == "translation")
          path = Path::Translation;
        else if (ch.target_path == "scale")
          path = Path::Scale;
        else if (ch.target_path == "weights")
          path = Path::Weights;
        else
          fail(cctx + ": unknown target path '" + ch.target_path + "'");
        if (ch.target_node < 0 || std::size_t(ch.target_node) >= doc.nodes.size())
          fail(cctx + " targets node " + std::to_string(target_node) + ", which does not exist");
        const std::size_t s = std::size_t(ch.sampler);
        const tinygltf::AnimationSampler& sampler = anim.samplers[s];
        const std::string sctx = where(a, s);
        Interpolation interp;
        if (sampler.interpolation == "LINEAR")
          interp = Interpolation::Linear;
        else if (sampler.interpolation == "STEP")
          interp = Interpolation::Step;
        else if (sampler.interpolation == "CUBICSPLINE")
          interp = Interpolation::CubicSpline;
        else
          fail(sctx + ": unknown interpolation '" + sampler.interpolation + "'");

        const std::vector<float>& times = input_times(sampler.input, sctx);
        if (interp == Interpolation::CubicSpline && times.size() < 2)
          fail(sctx + ": a CUBICSPLINE sampler needs at least 2 keyframes, input accessor " +
               std::to_string(sampler.input) + " has " + std::to_string(times.size()));
        src.sampler_times[a][s] = times;

        const std::string octx = sctx + ": output accessor " + std::to_string(sampler.output);
        detail::AccessorDesc d = describe(sampler.output, sctx);
        const bool norm_int = d.normalized && d.component_type != detail::kFloat &&
                              d.component_type != detail::kUnsignedInt;
        const bool float_ok = d.component_type == detail::kFloat && !d.normalized;
        const std::size_t want_components = path == Path::Rotation  ? 4
                                            : path == Path::Weights ? 1
                                                                    : 3;
        const bool type_ok =
            path == Path::Rotation || path == Path::Weights ? float_ok || norm_int : float_ok;
        if (d.components != want_components || !type_ok)
          fail(octx + " has the wrong type for a " + to_string(path) +
               " output: " + std::to_string(d.components) + " x componentType " +
               std::to_string(d.component_type) + (d.normalized ? " normalized" : "") +
               (path == Path::Rotation  ? " (must be VEC4 float or normalized byte/short)"
                : path == Path::Weights ? " (must be SCALAR float or normalized byte/short)"
                                        : " (must be VEC3 float)"));
        const std::size_t per_key = interp == Interpolation::CubicSpline ? 3 : 1;
        std::size_t elements = per_key;
        if (path == Path::Weights) {
          const std::size_t targets = morph_targets(ch.target_node);
          if (targets == 0)
            fail(cctx + ": weights channel targets node " + std::to_string(ch.target_node) +
                 ", which has no morph targets");
          elements *= targets;
        }
        if (d.count / elements != times.size() || d.count % elements != 0)
          fail(octx + " has " + std::to_string(d.count) + " elements for " +
               std::to_string(times.size()) + " key times (expected " +
               std::to_string(times.size() * elements) + ")");
        std::vector<float> v = floats(d, sampler.output, sctx);
        for (std::size_t i = 0; i < v.size(); ++i)
          if (!std::isfinite(v[i]))
            fail(octx + ": element " + std::to_string(i / want_components) + " is not finite (" +
                 std::to_string(v[i]) + ")");

        ChannelInfo info;
        info.channel = int(c);
        info.node = ch.target_node;
        info.path = path;
        info.sampler = int(s);
        info.input_accessor = sampler.input;
        info.output_accessor = sampler.output;
        info.interpolation = interp;
        info.keys = times.size();
        info.component_type = d.component_type;
        info.normalized = d.normalized;
        info.pointer = np.has_value();
        out.channels.push_back(info);

        if (!any || times.front() < out.start) out.start = times.front();
        if (!any || times.back() > out.end) out.end = times.back();
        any = true;

        auto key = [&](std::size_t k, std::size_t slot) { return (k * per_key + slot); };
        if (path == Path::Rotation) {
          RotationChannel r;
          r.channel = int(c);
          r.node = ch.target_node;
          r.sampler = int(s);
          r.input_accessor = sampler.input;
          r.output_accessor = sampler.output;
          r.source_interpolation = interp;
          r.source_keys = times.size();
          r.pointer = np.has_value();
          r.track.interpolation = interp;
          r.track.times = times;
          const std::size_t value_slot = per_key == 3 ? 1 : 0;
          auto q = [&](std::size_t e) { return quat_from_xyzw(&v[4 * e]); };
          for (std::size_t k = 0; k < times.size(); ++k) {
            r.track.values.push_back(q(key(k, value_slot)));
            if (per_key == 3) {
              r.track.in_tangents.push_back(q(key(k, 0)));
              r.track.out_tangents.push_back(q(key(k, 2)));
            }
          }
          if (d.normalized && d.component_type == detail::kShort)
            r.encoding = Encoding::Int16;
          else if (d.normalized && d.component_type == detail::kByte)
            r.encoding = Encoding::Int8;
          else
            r.encoding = Encoding::Float;
          // rotclean's own mark: the budget this output was compressed at (see document.hpp).
          if (const json& acc = array("accessors")[std::size_t(sampler.output)]; acc.is_object()) {
            auto ex = acc.find("extras");
            if (ex != acc.end() && ex->is_object()) {
              auto mark = ex->find("rotclean_budget");
              if (mark != ex->end() && mark->is_string())
                r.compressed_at = mark->get<std::string>();
            }
          }
          out.rotations.push_back(std::move(r));
        } else if (path != Path::Weights) {
          Vec3Channel t;
          t.channel = int(c);
          t.node = ch.target_node;
          t.pointer = np.has_value();
          t.track.interpolation = interp;
          t.track.times = times;
          const std::size_t value_slot = per_key == 3 ? 1 : 0;
          auto vec = [&](std::size_t e) { return glm::vec3(v[3 * e], v[3 * e + 1], v[3 * e + 2]); };
          for (std::size_t k = 0; k < times.size(); ++k) {
            t.track.values.push_back(vec(key(k, value_slot)));
            if (per_key == 3) {
              t.track.in_tangents.push_back(vec(key(k, 0)));
              t.track.out_tangents.push_back(vec(key(k, 2)));
            }
          }
          (path == Path::Translation ? out.translations : out.scales).push_back(std::move(t));
        }
      }
      doc.animations.push_back(std::move(out));
    }
  }
};

Document load_impl(std::span<const std::uint8_t> bytes, const std::string& name,
                   const fs::path& base_dir, const LoadOptions& options) {
  Document doc;
  auto src = std::make_shared<SourceFile>();
  src->name = name;
  src->base_dir = base_dir;
  fs::path ext = fs::path(name).extension();
  src->glb = detail::has_glb_magic(bytes) || ext == ".glb" || ext == ".GLB";
  Loader loader{name, options, *src, doc, {}, {}, {}};
  try {
    loader.parse(bytes, src->glb);
    loader.load_nodes();
    loader.load_animations();
  } catch (const nlohmann::json::exception& e) {
    // A JSON value of an unexpected type somewhere we read it.
    throw InputError(name + ": malformed glTF JSON: " + e.what());
  }
  doc.path = name;
  doc.source = std::move(src);
  return doc;
}

}  // namespace

Document load_from_memory(const std::vector<std::uint8_t>& bytes, const std::string& name,
                          const fs::path& base_dir, const LoadOptions& options) {
  return load_impl(bytes, name, base_dir, options);
}

Document load(const fs::path& path, const LoadOptions& options) {
  const std::string name = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(name + ": no such file");
  if (fs::is_directory(path, ec)) throw InputError(name + ": is a folder, not a glTF file");
  std::vector<std::uint8_t> bytes;
  std::string err;
  if (!read_whole_file(&bytes, &err, name, nullptr))
    throw InputError(name + ": cannot read the file" + (err.empty() ? "" : " (" + err + ")"));
  Document doc = load_impl(bytes, name, path.parent_path(), options);
  doc.path = path;
  return doc;
}

}  // namespace rotclean
