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
#include "gltf_loader.hpp"
#include "gltf_meshopt.hpp"
#include "gltf_pointer.hpp"
#include "gltf_release.hpp"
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

// Whether `file` is exactly make_glb(json, bin, with_bin), as most writers write a GLB: then
// tinygltf can read the file itself instead of a copy.
bool is_canonical_glb(std::span<const std::uint8_t> file, std::string_view json,
                      std::span<const std::uint8_t> bin, bool with_bin) {
  const detail::GlbFrame frame = detail::glb_frame(json, bin.size(), with_bin);
  const std::size_t total = frame.head.size() + (with_bin ? bin.size() + frame.tail_zeros : 0);
  if (file.size() != total || !std::equal(frame.head.begin(), frame.head.end(), file.begin()))
    return false;
  if (!with_bin) return true;
  if (bin.data() != file.data() + frame.head.size()) return false;
  return std::all_of(file.end() - std::ptrdiff_t(frame.tail_zeros), file.end(),
                     [](std::uint8_t b) { return b == 0; });
}

}  // namespace

}  // namespace rotclean

namespace rotclean::detail::gltf_read {

void Loader::precheck_json() {
  const json& j = src.json;
  if (!j.is_object()) fail("broken JSON: the top level is not an object");
  check([&] { detail::check_asset(j); });
  refuse_khr_meshopt(j);
  const json& buffers = array("buffers");
  const json& views = array("bufferViews");
  precheck_buffer_views(buffers, views);
  precheck_view_refs("images", "image", views.size());
  precheck_view_refs("accessors", "accessor", views.size());
}

void Loader::refuse_khr_meshopt(const json& j) const {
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
}

void Loader::precheck_buffer_views(const json& buffers, const json& views) const {
  for (std::size_t i = 0; i < buffers.size(); ++i)
    if (!buffers[i].is_object()) fail("buffer " + std::to_string(i) + " is not an object");
  std::vector<std::size_t> buffer_lengths;
  for (const json& b : buffers) {
    long long blen = -1;
    get_index(b, "byteLength", blen);
    buffer_lengths.push_back(blen < 0 ? 0 : std::size_t(blen));
  }
  for (std::size_t i = 0; i < views.size(); ++i)
    precheck_view(i, views[i], buffers, buffer_lengths);
}

void Loader::precheck_view(std::size_t i, const json& v, const json& buffers,
                           const std::vector<std::size_t>& buffer_lengths) const {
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
  // Every compressed view is checked (cheap, JSON only); only animation data is decoded.
  if (detail::meshopt_extension(v)) precheck_meshopt_view(i, v, buffers, buffer_lengths);
}

void Loader::precheck_meshopt_view(std::size_t i, const json& v, const json& buffers,
                                   const std::vector<std::size_t>& buffer_lengths) const {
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

void Loader::precheck_view_refs(const char* key, const char* what, std::size_t views) const {
  const json& objects = array(key);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    long long v = 0;
    if (objects[i].is_object() && get_index(objects[i], "bufferView", v) &&
        (v < 0 || std::size_t(v) >= views))
      fail(std::string(what) + " " + std::to_string(i) + " refers to bufferView " +
           std::to_string(v) + ", which does not exist");
  }
}

std::vector<bool> Loader::placeholder_buffers(bool glb) const {
  const json& buffers = array("buffers");
  std::vector<bool> hide(buffers.size(), false);
  for (std::size_t i = 0; i < buffers.size(); ++i) hide[i] = detail::is_fallback_buffer(buffers[i]);
  for (const json& v : array("bufferViews")) {
    if (!detail::meshopt_extension(v)) continue;
    const std::size_t b = v["buffer"].get<std::size_t>();
    if (!buffers[b].contains("uri") && !(glb && b == 0)) hide[b] = true;
  }
  return hide;
}

bool Loader::sanitize_for_tinygltf(std::string& out, bool glb) {
  json copy;
  bool changed = hide_draco_indices(copy);
  src.placeholder_buffers = placeholder_buffers(glb);
  for (std::size_t i = 0; i < src.placeholder_buffers.size(); ++i) {
    if (!src.placeholder_buffers[i]) continue;
    if (!changed) copy = src.json;
    changed = true;
    // One byte of data: tinygltf wants a uri and a matching length.
    copy["buffers"][i] = {{"byteLength", 1}, {"uri", "data:application/octet-stream;base64,AA=="}};
  }
  if (changed) out = copy.dump();
  return changed;
}

bool Loader::hide_draco_indices(json& copy) const {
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

void Loader::parse_json(std::span<const std::uint8_t> bytes, bool glb, std::string_view& text,
                        std::optional<std::span<const std::uint8_t>>& bin) {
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
}

void Loader::run_tinygltf(std::span<const std::uint8_t> file, std::string_view text,
                          std::optional<std::span<const std::uint8_t>> bin, bool glb,
                          const fs::path& base) {
  // tinygltf 2.7 refuses primitive indices without a bufferView, which is exactly what
  // KHR_draco_mesh_compression primitives have: hide those from it (the writer uses the
  // original JSON anyway).
  // EXT_meshopt_compression fallback buffers may hold no data: hidden too.
  std::string sanitized;
  const bool was_sanitized = sanitize_for_tinygltf(sanitized, glb);
  if (was_sanitized) text = sanitized;
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keep_image, nullptr);
  FsContext ctx;
  ctx.base = base.lexically_normal().string();
  while (ctx.base.size() > 1 && ctx.base.back() == '/') ctx.base.pop_back();
  loader.SetFsCallbacks({&file_exists, &expand_path, &read_whole_file, &write_whole_file, &ctx});
  std::string err, warn;
  bool ok = false;
  try {
    if (glb) {
      // tinygltf re-checks the container; hand it the canonical form of what we validated (the
      // file itself when it is in that form already, as most writers write it: no copy).
      const std::span<const std::uint8_t> data = bin ? *bin : std::span<const std::uint8_t>{};
      std::vector<std::uint8_t> canonical;
      std::span<const std::uint8_t> glb_bytes = file;
      if (was_sanitized || !is_canonical_glb(file, text, data, bin && !data.empty())) {
        canonical = detail::make_glb(text, data, bin && !data.empty());
        glb_bytes = canonical;
      }
      ok = loader.LoadBinaryFromMemory(&src.model, &err, &warn, glb_bytes.data(),
                                       static_cast<unsigned>(glb_bytes.size()), ctx.base);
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
}

void Loader::check_loaded(std::size_t file_size, const fs::path& base) {
  const json& buffers = array("buffers");
  if (src.model.buffers.size() != buffers.size()) fail("tinygltf lost buffers");
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    if (src.placeholder_buffers[i]) continue;  // a 1-byte stand-in, never read
    long long blen = 0;
    get_index(buffers[i], "byteLength", blen);
    if (src.model.buffers[i].data.size() < std::size_t(blen))
      fail("buffer " + std::to_string(i) + " holds " +
           std::to_string(src.model.buffers[i].data.size()) + " bytes, less than its byteLength " +
           std::to_string(blen));
  }
  std::size_t file_bytes = file_size;
  for (const tinygltf::Buffer& b : src.model.buffers) file_bytes += b.data.size();
  check([&] { detail::check_animation_cost(src.json, src.model, file_bytes); });
  // External images are not loaded by tinygltf; the writer needs them: check they exist.
  std::error_code ec;
  for (const tinygltf::Image& image : src.model.images) {
    if (image.bufferView >= 0 || image.uri.empty() || detail::is_data_uri(image.uri)) continue;
    fs::path p = base / detail::uri_decode(image.uri);
    if (!fs::is_regular_file(p, ec)) fail("missing external file '" + p.string() + "'");
  }
}

void Loader::parse(std::span<const std::uint8_t> bytes, bool glb) {
  std::string_view text;
  std::optional<std::span<const std::uint8_t>> bin;
  parse_json(bytes, glb, text, bin);
  std::error_code ec;
  const fs::path base = fs::absolute(src.base_dir.empty() ? fs::path(".") : src.base_dir, ec);
  run_tinygltf(bytes, text, bin, glb, base);
  check_loaded(bytes.size(), base);
}

void Loader::load_nodes() {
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

}  // namespace rotclean::detail::gltf_read

namespace rotclean {
namespace {

using detail::gltf_read::Loader;

// `release`: the caller's copy of the file's bytes, freed once tinygltf holds what it needs
// (the tracks are read from tinygltf's buffers), so the file is not held twice while they are.
Document load_impl(std::span<const std::uint8_t> bytes, const std::string& name,
                   const fs::path& base_dir, const LoadOptions& options,
                   std::vector<std::uint8_t>* release = nullptr) {
  Document doc;
  auto src = std::make_shared<SourceFile>();
  src->name = name;
  src->base_dir = base_dir;
  fs::path ext = fs::path(name).extension();
  src->glb = detail::has_glb_magic(bytes) || ext == ".glb" || ext == ".GLB";
  Loader loader{name, options, *src, doc, {}, {}, {}, {}};
  try {
    loader.parse(bytes, src->glb);
    if (release) std::vector<std::uint8_t>().swap(*release);
    loader.load_nodes();
    loader.load_animations();
    if (!options.keep_rotation_bytes) detail::release_rewritten_rotation_data(doc, *src);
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
  Document doc = load_impl(bytes, name, path.parent_path(), options, &bytes);
  doc.path = path;
  return doc;
}

}  // namespace rotclean
