// Packing the output (gltf_builder.hpp): buffer 0 made of the kept views and the new ones, meshopt
// streams where they pay, the buffers array and the extension's declarations.
#include <algorithm>
#include <span>

#include "accessor.hpp"
#include "gltf_accessor.hpp"
#include "gltf_builder.hpp"
#include "gltf_image.hpp"
#include "gltf_meshopt.hpp"
#include "gltf_refs.hpp"
#include "gltf_uri.hpp"

namespace rotclean::detail::gltf_write {

using detail::find_path;
using detail::is_data_uri;
using detail::uri_decode;

void Builder::put_compressed(Packing& pk, json& v, std::span<const std::uint8_t> compressed) {
  Pieces& bin = plan.bin;
  bin.pad_to(0);
  json& e = v["extensions"][detail::kMeshoptExtension];
  e["buffer"] = 0;
  e["byteOffset"] = bin.size();
  e["byteLength"] = compressed.size();
  bin.append(compressed);
  // The parent range in the fallback buffer keeps its offset's remainder mod 4.
  const std::size_t mod = v.value("byteOffset", std::size_t(0)) % 4;
  while (pk.fallback_length % 4 != mod) ++pk.fallback_length;
  v["buffer"] = pk.fallback_index;
  v["byteOffset"] = pk.fallback_length;
  pk.fallback_length += v["byteLength"].get<std::size_t>();
  ++pk.compressed_views;
}

void Builder::put_plain(Packing& pk, std::span<const std::uint8_t> bytes) {
  Pieces& bin = plan.bin;
  bin.pad_to(0);
  json v = {{"buffer", 0}, {"byteLength", bytes.size()}};
  if (!bin.empty()) v["byteOffset"] = bin.size();
  bin.append(bytes);
  pk.views.push_back(std::move(v));
}

void Builder::keep_old_views(Packing& pk) {
  const json& old_views = source_array("bufferViews");
  if (!src.model.buffers.empty()) {
    if (!src.placeholder_buffers.empty() && src.placeholder_buffers[0])
      internal(
          "buffer 0 is an EXT_meshopt_compression fallback without data, and an "
          "extension this writer does not know keeps every buffer in place");
    plan.bin.append(src.model.buffers[0].data);
  }
  for (std::size_t i = 0; i < old_view_count; ++i) {
    pk.views.push_back(old_views[i]);
    if (detail::meshopt_extension(old_views[i])) ++pk.compressed_views;
  }
}

void Builder::copy_compressed_view(Packing& pk, std::size_t i, json v,
                                   const std::vector<std::size_t>& lengths) {
  try {
    const detail::MeshoptView m = detail::parse_meshopt_view(v, lengths);
    const std::vector<unsigned char>& data = src.model.buffers.at(m.buffer).data;
    if (m.byte_offset > data.size() || m.byte_length > data.size() - m.byte_offset)
      internal("bufferView " + std::to_string(i) + ": compressed data outside its buffer");
    put_compressed(pk, v,
                   std::span<const std::uint8_t>(data.data() + m.byte_offset, m.byte_length));
  } catch (const detail::MeshoptError& e) {
    internal("bufferView " + std::to_string(i) + ": " + e.what());
  }
  pk.views.push_back(std::move(v));
}

void Builder::copy_old_views(Packing& pk) {
  const json& old_views = source_array("bufferViews");
  std::vector<std::size_t> lengths;
  for (const json& b : source_array("buffers"))
    lengths.push_back(b.value("byteLength", std::size_t(0)));
  Pieces& bin = plan.bin;
  for (std::size_t i = 0; i < old_view_count; ++i) {
    if (view_map[i] < 0) continue;
    json v = old_views[i];
    if (detail::meshopt_extension(v)) {
      copy_compressed_view(pk, i, std::move(v), lengths);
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
    bin.pad_to(mod);
    v["buffer"] = 0;
    if (bin.size() == 0)
      v.erase("byteOffset");
    else
      v["byteOffset"] = bin.size();
    bin.append(bytes);
    pk.views.push_back(std::move(v));
  }
}

void Builder::put_new_views(Packing& pk) {
  Pieces& bin = plan.bin;
  for (NewView& nv : new_views) {
    if (nv.meshopt_stride == 0) {
      // The plan owns them now (borrowed bytes stay where they are).
      put_plain(pk, nv.bytes.empty() ? nv.borrowed : bin.keep(std::move(nv.bytes)));
      continue;
    }
    const std::vector<std::uint8_t>& bytes = nv.bytes;
    std::vector<std::uint8_t> compressed;
    try {
      compressed = detail::meshopt_encode_attributes(bytes, nv.meshopt_stride);
    } catch (const detail::MeshoptError& e) {
      internal(e.what());
    }
    if (compressed.size() >= bytes.size()) {
      put_plain(pk, bin.keep(detail::meshopt_unfiltered(bytes, nv.meshopt_stride, nv.filter)));
      continue;
    }
    json e = {{"buffer", 0},
              {"byteLength", compressed.size()},
              {"byteStride", nv.meshopt_stride},
              {"count", bytes.size() / nv.meshopt_stride},
              {"mode", "ATTRIBUTES"}};
    if (nv.filter != detail::MeshoptFilter::None) e["filter"] = detail::to_string(nv.filter);
    json v = {{"buffer", pk.fallback_index}, {"byteLength", bytes.size()}};
    v["extensions"][detail::kMeshoptExtension] = std::move(e);
    put_compressed(pk, v, bin.keep(std::move(compressed)));
    pk.views.push_back(std::move(v));
    std::vector<std::uint8_t>().swap(nv.bytes);  // in the buffer now, compressed
  }
}

json Builder::output_buffers(const Packing& pk) {
  const json& old_buffers = source_array("buffers");
  const Pieces& bin = plan.bin;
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
    for (std::size_t i = 1; i < old_buffers.size(); ++i) buffers.push_back(kept_buffer(i));
    if (bin.empty() && !old_buffers.empty()) internal("safe mode lost buffer 0");
  }
  if (pk.fallback_length > 0) {
    if (buffers.size() != pk.fallback_index) internal("the fallback buffer lost its place");
    json fb = {{"byteLength", pk.fallback_length}};
    fb["extensions"][detail::kMeshoptExtension] = {{"fallback", true}};
    buffers.push_back(std::move(fb));
  }
  return buffers;
}

json Builder::kept_buffer(std::size_t i) {
  json b = source_array("buffers")[i];
  const std::string uri = b.value("uri", std::string());
  if (i < src.placeholder_buffers.size() && src.placeholder_buffers[i])
    b.erase("uri");  // a fallback rotclean never loaded: stays a placeholder
  else if (target == Target::Glb && !uri.empty() && !is_data_uri(uri))
    b["uri"] =
        "data:application/octet-stream;base64," + detail::base64_encode(src.model.buffers[i].data);
  else if (target == Target::Gltf && !uri.empty() && !is_data_uri(uri))
    plan.copies.push_back({src.base_dir / uri_decode(uri), uri});
  return b;
}

void Builder::pack() {
  json& j = plan.j;
  Packing pk;
  pk.fallback_index = safe ? std::max<std::size_t>(source_array("buffers").size(), 1) : 1;
  if (safe)
    keep_old_views(pk);
  else
    copy_old_views(pk);
  put_new_views(pk);
  if (pk.views.empty())
    j.erase("bufferViews");
  else
    j["bufferViews"] = std::move(pk.views);
  json buffers = output_buffers(pk);
  if (buffers.empty())
    j.erase("buffers");
  else
    j["buffers"] = std::move(buffers);
  declare_meshopt(pk.compressed_views > 0);
}

void Builder::declare_meshopt(bool used) {
  json& j = plan.j;
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    json* list = find_path(j, {key});
    if (list && !list->is_array()) continue;  // not ours to repair
    if (used) {
      if (!list) list = &(j[key] = json::array());
      if (std::find(list->begin(), list->end(), detail::kMeshoptExtension) == list->end())
        list->push_back(detail::kMeshoptExtension);
    } else if (list) {
      list->erase(std::remove(list->begin(), list->end(), detail::kMeshoptExtension), list->end());
      if (list->empty()) j.erase(key);
    }
  }
}

}  // namespace rotclean::detail::gltf_write
