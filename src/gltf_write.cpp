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
// Files are written atomically (atomic_files.hpp); new accessors are gltf_write_accessors.cpp's,
// the packing of buffer 0 is gltf_pack.cpp.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "accessor.hpp"
#include "atomic_files.hpp"
#include "fingerprint.hpp"
#include "glb.hpp"
#include "gltf_accessor.hpp"
#include "gltf_builder.hpp"
#include "gltf_image.hpp"
#include "gltf_meshopt.hpp"
#include "gltf_refs.hpp"
#include "gltf_release.hpp"
#include "gltf_uri.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/meshopt_quat.hpp"
#include "rotclean/quat.hpp"
#include "source_file.hpp"

namespace rotclean {
namespace fs = std::filesystem;
using detail::find_path;
using detail::Fingerprint;
using detail::for_each_accessor_ref;
using detail::for_each_view_ref_of_accessor;
using detail::for_each_view_ref_outside_accessors;
using detail::is_data_uri;
using detail::Transaction;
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

std::vector<std::uint8_t> read_file(const fs::path& p, const std::string& out_name) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw OutputError(out_name + ": cannot read " + p.string() + " to embed it");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

bool detail::writer_keeps_old_data(const json& gltf) {
  const json* used = find_path(gltf, {"extensionsUsed"});
  if (used && used->is_array())
    for (const json& e : *used)
      if (!e.is_string() || !kHarmlessExtensions.count(e.get<std::string>())) return true;
  return false;
}

using detail::gltf_write::Builder;
using detail::gltf_write::FileCopy;
using detail::gltf_write::Plan;
using detail::gltf_write::Target;

namespace detail::gltf_write {

void Builder::decide_mode() { safe = writer_keeps_old_data(src.json); }

void Builder::mark() {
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

std::optional<Builder::SamplerKey> Builder::channel_sampler(std::size_t a, std::size_t c,
                                                            long long s, const json& samplers) {
  if (src.skipped_channel[a][c]) {
    const json& old = samplers[std::size_t(s)];
    auto remap = [&](const char* k) {
      long long i = old.value(k, -1LL);
      return i >= 0 && std::size_t(i) < accessor_map.size() ? accessor_map[std::size_t(i)] : -1;
    };
    return SamplerKey{s, remap("input"), remap("output"),
                      old.value("interpolation", std::string("LINEAR"))};
  }
  const std::string ctx = "animation " + std::to_string(a) + " channel " + std::to_string(c);
  const Animation& da = doc.animations[a];
  auto rot = std::find_if(da.rotations.begin(), da.rotations.end(),
                          [&](const RotationChannel& r) { return r.channel == int(c); });
  if (rot != da.rotations.end()) {
    if (rot->remove) return std::nullopt;
    const int in = add_times(rot->track.times, ctx);
    const int out = add_rotation_output(*rot, ctx);
    return SamplerKey{s, in, out, to_string(rot->track.interpolation)};
  }
  auto info = std::find_if(da.channels.begin(), da.channels.end(),
                           [&](const ChannelInfo& i) { return i.channel == int(c); });
  if (info == da.channels.end()) internal(ctx + " is missing from the document");
  const int in = add_times(src.sampler_times[a][std::size_t(s)], ctx);
  const int out = copy_output(info->output_accessor, ctx);
  return SamplerKey{s, in, out, to_string(info->interpolation)};
}

bool Builder::rebuild_animation(std::size_t a, json& anim) {
  const json& channels = anim["channels"];
  const json& samplers = anim["samplers"];
  json out_channels = json::array(), out_samplers = json::array();
  std::map<SamplerKey, int> sampler_index;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    json ch = channels[c];
    const long long s = ch.value("sampler", -1LL);
    const std::optional<SamplerKey> key = channel_sampler(a, c, s, samplers);
    if (!key) continue;
    auto found = sampler_index.find(*key);
    if (found == sampler_index.end()) {
      json o = samplers[std::size_t(s)];
      o["input"] = std::get<1>(*key);
      o["output"] = std::get<2>(*key);
      o["interpolation"] = std::get<3>(*key);
      out_samplers.push_back(std::move(o));
      found = sampler_index.emplace(*key, int(out_samplers.size() - 1)).first;
    }
    ch["sampler"] = found->second;
    out_channels.push_back(std::move(ch));
  }
  if (out_channels.empty()) return false;  // an animation needs a channel: drop it
  anim["channels"] = std::move(out_channels);
  anim["samplers"] = std::move(out_samplers);
  return true;
}

void Builder::rebuild_animations() {
  json* anims = find_path(plan.j, {"animations"});
  if (!anims || !anims->is_array()) return;
  if (anims->size() != doc.animations.size() || src.skipped_channel.size() != anims->size())
    internal("the document's animations do not match its source file");
  json kept = json::array();
  for (std::size_t a = 0; a < anims->size(); ++a) {
    json& anim = (*anims)[a];
    if (rebuild_animation(a, anim)) kept.push_back(std::move(anim));
  }
  if (kept.empty())
    plan.j.erase("animations");
  else
    *anims = std::move(kept);
}

void Builder::handle_images() {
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

void Builder::renumber() {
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

Plan Builder::run() {
  plan.j = src.json;
  decide_mode();
  if (options.meshopt) find_rotation_times();
  mark();
  rebuild_animations();
  renumber();
  handle_images();
  pack();
  return std::move(plan);
}

}  // namespace detail::gltf_write

namespace {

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

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

void write_glb(const Document& doc, const fs::path& out, const fs::path& dir,
               const std::string& name, const WriteOptions& options) {
  Transaction tx;
  tx.out_name = name;
  Plan plan = make_plan(doc, Target::Glb, name, options);
  // Header and JSON, the buffer's pieces as they are, its padding: never one more copy.
  detail::GlbFrame frame;
  try {
    frame = detail::glb_frame(dump(plan.j, -1, name), plan.bin.size(), !plan.bin.empty());
  } catch (const detail::GlbError& e) {
    throw OutputError(name + ": " + e.what());
  }
  const std::uint8_t zeros[4] = {0, 0, 0, 0};
  std::vector<std::span<const std::uint8_t>> pieces = {frame.head};
  pieces.insert(pieces.end(), plan.bin.parts().begin(), plan.bin.parts().end());
  pieces.push_back({zeros, frame.tail_zeros});
  // Files the GLB could not embed (images of unknown type) go beside it.
  std::error_code ec;
  for (const FileCopy& c : plan.copies) {
    const fs::path to = dir / uri_decode(c.uri);
    if (fs::exists(to, ec) && fs::equivalent(to, c.from, ec)) continue;
    fs::create_directories(to.parent_path(), ec);
    tx.add(to, read_file(c.from, name));
  }
  tx.add(out, pieces);
  tx.commit();
}

// The external files of a .gltf, placed in `dir` beside it.
void add_copies(Plan& plan, const fs::path& dir, const std::string& name, Transaction& tx) {
  std::error_code ec;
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
}

void write_gltf(const Document& doc, const fs::path& out, const fs::path& dir,
                const std::string& name, const WriteOptions& options) {
  Transaction tx;
  tx.out_name = name;
  Plan plan = make_plan(doc, Target::Gltf, name, options);
  fs::path bin_path = out;
  bin_path.replace_extension(".bin");
  if (plan.j.contains("buffers") && !plan.bin.empty())
    plan.j["buffers"][0]["uri"] = detail::uri_encode(bin_path.filename().string());
  add_copies(plan, dir, name, tx);
  if (!plan.bin.empty()) tx.add(bin_path, plan.bin.parts());
  const std::string text = dump(plan.j, 2, name);
  tx.add(out, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                            text.size()));
  tx.commit();
}

}  // namespace

std::vector<std::uint8_t> write_glb_to_memory(const Document& doc, const WriteOptions& options) {
  Plan plan = make_plan(doc, Target::Glb, "(memory)", options);
  try {
    return detail::make_glb(dump(plan.j, -1, "(memory)"), plan.bin.joined(), !plan.bin.empty());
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
  if (ext == ".glb")
    write_glb(doc, out, dir, name, options);
  else
    write_gltf(doc, out, dir, name, options);
}

}  // namespace rotclean
