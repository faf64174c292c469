#include "gltf_canon.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace rotclean::test {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

Bytes read_all(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_all(const fs::path& file, const Bytes& bytes) {
  fs::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

// RFC 3986 percent-decoding of a relative URI reference (what glTF URIs are).
std::string uri_decode(const std::string& uri) {
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size()) {
      out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

std::string base64_encode(const Bytes& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < in.size(); i += 3) {
    std::uint32_t v = std::uint32_t(in[i]) << 16;
    if (i + 1 < in.size()) v |= std::uint32_t(in[i + 1]) << 8;
    if (i + 2 < in.size()) v |= in[i + 2];
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < in.size() ? t[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? t[v & 63] : '=';
  }
  return out;
}

// An accessor by content: what it means, not where it lives.
json canon_accessor(const Loaded& l, int a, bool with_min_max) {
  const json& acc = l.j["accessors"].at(a);
  json c = {{"type", acc["type"]},
            {"componentType", acc["componentType"]},
            {"normalized", acc.value("normalized", false)},
            {"count", acc["count"]},
            {"data", fnv_hex(accessor_bytes(l.j, l.buffers, a))}};
  for (const char* key : {"name", "extras", "extensions"})
    if (acc.contains(key)) c[key] = acc[key];
  if (with_min_max) {
    for (const char* key : {"min", "max"})
      if (acc.contains(key)) c[key] = acc[key];
  }
  return c;
}

bool is_value(const json& v, const json& def) { return v == def; }

// Drops values equal to the spec's defaults (a writer may spell them out or leave them out).
void strip_defaults(json& obj, const std::vector<std::pair<std::string, json>>& defaults) {
  for (const auto& [key, def] : defaults)
    if (obj.contains(key) && is_value(obj[key], def)) obj.erase(key);
}

// Recursively removes nulls and empty objects / arrays.
void prune(json& v) {
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end();) {
      prune(*it);
      if (it->is_null() || ((it->is_object() || it->is_array()) && it->empty()))
        it = v.erase(it);
      else
        ++it;
    }
  } else if (v.is_array()) {
    for (auto& e : v) prune(e);
  }
}

void strip_texture_info(json& m) {
  for (auto& [key, val] : m.items()) {
    if (!val.is_object()) continue;
    if (val.contains("index"))
      strip_defaults(val, {{"texCoord", 0}, {"scale", 1.0}, {"strength", 1.0}});
    strip_texture_info(val);
  }
}

// Gives every animation sampler its own input and output accessor, each in its own bufferView,
// as some exporters write them (one view per accessor, no sharing). The writer then stores fewer
// views than it drops (it shares equal key times), so any index it renumbers wrongly shows.
// Strided, sparse and compressed accessors are left as they are. The old ones stay, unused.
void spread_animation_views(json& j) {
  if (!j.contains("animations")) return;
  const std::size_t old_views = j["bufferViews"].size();
  for (json& anim : j["animations"])
    for (json& sampler : anim["samplers"])
      for (const char* key : {"input", "output"}) {
        const json a = j["accessors"].at(sampler[key].get<std::size_t>());
        if (!a.contains("bufferView") || a.contains("sparse")) continue;
        const json& v = j["bufferViews"].at(a["bufferView"].get<std::size_t>());
        if (v.contains("byteStride") || v.contains("extensions")) continue;
        const std::size_t size = std::size_t(component_size(a["componentType"])) *
                                 std::size_t(component_count(a["type"])) *
                                 a["count"].get<std::size_t>();
        json nv = {{"buffer", v.value("buffer", 0)},
                   {"byteOffset",
                    v.value("byteOffset", std::size_t{0}) + a.value("byteOffset", std::size_t{0})},
                   {"byteLength", size}};
        json na = a;
        na.erase("byteOffset");
        na["bufferView"] = j["bufferViews"].size();
        j["bufferViews"].push_back(std::move(nv));
        sampler[key] = j["accessors"].size();
        j["accessors"].push_back(std::move(na));
      }
  // The new views go first (animation data before mesh data, as those exporters order them), so
  // that the old mesh views sit at the indices the writer's new views get.
  const std::size_t added = j["bufferViews"].size() - old_views;
  if (added == 0) return;
  json views = json::array();
  for (std::size_t v = old_views; v < j["bufferViews"].size(); ++v)
    views.push_back(j["bufferViews"][v]);
  for (std::size_t v = 0; v < old_views; ++v) views.push_back(j["bufferViews"][v]);
  j["bufferViews"] = std::move(views);
  auto moved = [&](json& ref) {
    const std::size_t v = ref.get<std::size_t>();
    ref = v >= old_views ? v - old_views : v + added;
  };
  for (json& a : j["accessors"]) {
    if (a.contains("bufferView")) moved(a["bufferView"]);
    if (a.contains("sparse"))
      for (const char* part : {"indices", "values"}) moved(a["sparse"][part]["bufferView"]);
  }
  if (j.contains("images"))
    for (json& img : j["images"])
      if (img.contains("bufferView")) moved(img["bufferView"]);
}

}  // namespace

Loaded from_bytes(const Bytes& bytes, const fs::path& base) {
  Loaded l;
  l.base = base;
  Bytes bin;
  if (auto glb = parse_glb(bytes)) {
    l.j = glb->json;
    bin = glb->bin;
  } else {
    l.j = json::parse(bytes.begin(), bytes.end());
  }
  l.buffers = resolve_buffers(l.j, bin, base);
  return l;
}

Loaded load_independent(const fs::path& file) {
  return from_bytes(read_all(file), file.parent_path());
}

Bytes image_bytes(const Loaded& l, const json& img) {
  if (img.contains("bufferView")) return view_bytes(l.j, l.buffers, img["bufferView"]);
  std::string uri = img.at("uri");
  if (uri.rfind("data:", 0) == 0) return base64_decode(uri.substr(uri.find(',') + 1));
  return read_all(l.base / uri_decode(uri));
}

bool targets_rotation(const json& target) {
  const std::string path = target.value("path", "");
  if (path == "rotation") return true;
  if (path != "pointer") return false;
  const json* ext = nullptr;
  if (target.contains("extensions") && target["extensions"].contains("KHR_animation_pointer"))
    ext = &target["extensions"]["KHR_animation_pointer"];
  if (!ext || !ext->contains("pointer") || !(*ext)["pointer"].is_string()) return false;
  const std::string p = (*ext)["pointer"];
  const std::string head = "/nodes/", tail = "/rotation";
  if (p.size() <= head.size() + tail.size() || p.rfind(head, 0) != 0 ||
      p.compare(p.size() - tail.size(), tail.size(), tail) != 0)
    return false;
  const std::string index = p.substr(head.size(), p.size() - head.size() - tail.size());
  return std::all_of(index.begin(), index.end(), [](char c) { return c >= '0' && c <= '9'; }) &&
         (index == "0" || index[0] != '0');
}

const char* to_string(Form form) {
  switch (form) {
    case Form::Glb:
      return "glb";
    case Form::GltfEmbedded:
      return "gltf-embedded";
    case Form::GltfExternal:
      return "gltf-external";
  }
  return "?";
}

fs::path write_in_form(const fs::path& rig, Form form, const fs::path& dir) {
  Asset a = read_self_contained(rig);
  spread_animation_views(a.json);
  const std::string stem = rig.stem().string();
  if (form == Form::Glb) {
    const fs::path out = dir / (stem + ".glb");
    write_all(out, pack_glb(a));
    return out;
  }
  const std::vector<Bytes> buffers = {a.bin};
  json& j = a.json;
  if (j.contains("images"))
    for (std::size_t i = 0; i < j["images"].size(); ++i) {
      json& img = j["images"][i];
      const Bytes bytes = view_bytes(j, buffers, img.at("bufferView"));
      const std::string mime = img.value("mimeType", "image/png");
      img.erase("bufferView");
      if (form == Form::GltfEmbedded) {
        img.erase("mimeType");
        img["uri"] = "data:" + mime + ";base64," + base64_encode(bytes);
      } else {
        // A subfolder and a file name with spaces: the URI must be percent-decoded to be found.
        // Every image is named .png, JPEGs too (exporters do that, and browsers load them): a
        // .glb must tag an embedded image with the type its bytes are, not its name's.
        const std::string name = stem + " image " + std::to_string(i) + ".png";
        write_all(dir / "tex dir" / name, bytes);
        std::string uri = "tex dir/" + name;
        for (std::size_t at; (at = uri.find(' ')) != std::string::npos;) uri.replace(at, 1, "%20");
        img.erase("mimeType");
        img["uri"] = uri;
      }
    }
  if (form == Form::GltfEmbedded) {
    j["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64_encode(a.bin);
  } else {
    j["buffers"][0]["uri"] = stem + ".bin";
    write_all(dir / (stem + ".bin"), a.bin);
  }
  const fs::path out = dir / (stem + ".gltf");
  const std::string text = j.dump(2);
  write_all(out, Bytes(text.begin(), text.end()));
  return out;
}

json canonical(const Loaded& l) {
  const json& j = l.j;
  json c = json::object();
  for (const char* key : {"scene", "scenes", "nodes", "materials", "textures", "samplers",
                          "cameras", "extensions", "extras"})
    if (j.contains(key)) c[key] = j[key];
  json asset = j.value("asset", json::object());
  asset.erase("generator");
  c["asset"] = asset;
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    if (!j.contains(key)) continue;
    std::vector<std::string> names = j[key];
    std::sort(names.begin(), names.end());
    c[key] = names;
  }
  if (c.contains("nodes")) {
    for (auto& n : c["nodes"])
      strip_defaults(
          n, {{"translation", {0.0, 0.0, 0.0}},
              {"rotation", {0.0, 0.0, 0.0, 1.0}},
              {"scale", {1.0, 1.0, 1.0}},
              {"matrix",
               {1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0}}});
  }
  if (c.contains("materials")) {
    for (auto& m : c["materials"]) {
      strip_defaults(m, {{"emissiveFactor", {0.0, 0.0, 0.0}},
                         {"alphaMode", "OPAQUE"},
                         {"alphaCutoff", 0.5},
                         {"doubleSided", false}});
      if (m.contains("pbrMetallicRoughness"))
        strip_defaults(m["pbrMetallicRoughness"], {{"baseColorFactor", {1.0, 1.0, 1.0, 1.0}},
                                                   {"metallicFactor", 1.0},
                                                   {"roughnessFactor", 1.0}});
      strip_texture_info(m);
    }
  }
  if (c.contains("samplers"))
    for (auto& s : c["samplers"]) strip_defaults(s, {{"wrapS", 10497}, {"wrapT", 10497}});
  if (j.contains("meshes")) {
    json meshes = j["meshes"];
    for (auto& m : meshes) {
      for (auto& p : m["primitives"]) {
        strip_defaults(p, {{"mode", 4}});
        for (auto& [name, a] : p["attributes"].items()) a = canon_accessor(l, a, true);
        if (p.contains("indices")) p["indices"] = canon_accessor(l, p["indices"], true);
        if (p.contains("targets"))
          for (auto& t : p["targets"])
            for (auto& [name, a] : t.items()) a = canon_accessor(l, a, true);
      }
    }
    c["meshes"] = meshes;
  }
  if (j.contains("skins")) {
    json skins = j["skins"];
    for (auto& s : skins)
      if (s.contains("inverseBindMatrices"))
        s["inverseBindMatrices"] = canon_accessor(l, s["inverseBindMatrices"], true);
    c["skins"] = skins;
  }
  if (j.contains("images")) {
    json images = json::array();
    for (const auto& img : j["images"]) {
      json ci = {{"bytes", fnv_hex(image_bytes(l, img))}};
      for (const char* key : {"name", "extras", "extensions"})
        if (img.contains(key)) ci[key] = img[key];
      images.push_back(ci);
    }
    c["images"] = images;
  }
  if (j.contains("animations")) {
    json anims = json::array();
    for (const auto& a : j["animations"]) {
      json ca = json::object();
      for (const char* key : {"name", "extras", "extensions"})
        if (a.contains(key)) ca[key] = a[key];
      ca["channels"] = json::array();
      // The animation's time range (its duration never changes, whatever compression does).
      double first = 1e30, last = -1e30;
      for (const auto& ch : a["channels"]) {
        const json& acc =
            l.j["accessors"][a["samplers"].at(ch["sampler"].get<int>())["input"].get<int>()];
        if (acc.contains("min")) first = std::min(first, acc["min"][0].get<double>());
        if (acc.contains("max")) last = std::max(last, acc["max"][0].get<double>());
      }
      // (to 1e-4 s: some sources' min/max are rounded, and the loader repairs them)
      ca["range"] = {std::round(first * 1e4) / 1e4, std::round(last * 1e4) / 1e4};
      for (const auto& ch : a["channels"]) {
        const json& s = a["samplers"].at(ch["sampler"].get<int>());
        const bool rotation = targets_rotation(ch["target"]);
        json cs = {{"interpolation", s.value("interpolation", "LINEAR")}};
        // Rotation tracks are rewritten (normalized, sign-continuous, reduced, quantized) into
        // fresh accessors (DESIGN.md): their keys are compared numerically elsewhere.
        if (!rotation) {
          cs["input"] = canon_accessor(l, s["input"], false);
          cs["output"] = canon_accessor(l, s["output"], false);
        }
        json cc = {{"target", ch["target"]}, {"sampler", cs}};
        for (const char* key : {"extras", "extensions"})
          if (ch.contains(key)) cc[key] = ch[key];
        ca["channels"].push_back(cc);
      }
      anims.push_back(ca);
    }
    c["animations"] = anims;
  }
  prune(c);
  return c;
}

std::string first_difference(const json& a, const json& b) {
  json patch = json::diff(a, b);
  if (patch.empty()) return "";
  std::string s = patch[0].dump();
  if (s.size() > 400) s = s.substr(0, 400) + "...";
  return s + " (" + std::to_string(patch.size()) + " differences)";
}

}  // namespace rotclean::test
