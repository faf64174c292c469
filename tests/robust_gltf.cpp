#include "robust_gltf.hpp"

#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace rotclean::test {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
Bytes read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
std::uint32_t le32(const Bytes& b, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}
void put32(Bytes& b, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
}
void pad4(Bytes& b, std::uint8_t fill) {
  while (b.size() % 4) b.push_back(fill);
}
Bytes data_uri_bytes(const std::string& uri) {
  auto comma = uri.find(',');
  if (comma == std::string::npos || uri.find(";base64") == std::string::npos)
    throw std::runtime_error("unsupported data URI");
  return base64_decode(uri.substr(comma + 1));
}
}  // namespace

Bytes base64_decode(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  Bytes out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    int v = value(c);
    if (v < 0) throw std::runtime_error("bad base64");
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xff));
    }
  }
  return out;
}

std::vector<Bytes> resolve_buffers(const json& j, const Bytes& glb_bin, const fs::path& base_dir) {
  std::vector<Bytes> out;
  for (const auto& b : j.value("buffers", json::array())) {
    if (!b.contains("uri")) {
      out.push_back(glb_bin);
    } else {
      std::string uri = b["uri"];
      out.push_back(uri.rfind("data:", 0) == 0 ? data_uri_bytes(uri) : read_file(base_dir / uri));
    }
  }
  return out;
}

std::optional<Asset> parse_glb(const Bytes& glb) {
  if (glb.size() < 20 || std::memcmp(glb.data(), "glTF", 4) != 0) return std::nullopt;
  std::size_t json_len = le32(glb, 12);
  if (le32(glb, 16) != 0x4E4F534A || 20 + json_len > glb.size()) return std::nullopt;
  Asset a;
  a.json = json::parse(glb.begin() + 20, glb.begin() + 20 + static_cast<long>(json_len));
  std::size_t at = 20 + json_len;
  if (at + 8 <= glb.size()) {
    std::size_t bin_len = le32(glb, at);
    if (le32(glb, at + 4) != 0x004E4942 || at + 8 + bin_len > glb.size()) return std::nullopt;
    a.bin.assign(glb.begin() + static_cast<long>(at + 8),
                 glb.begin() + static_cast<long>(at + 8 + bin_len));
  }
  return a;
}

Bytes pack_glb(const json& j, const Bytes& bin) { return pack_glb_text(j.dump(), bin); }

Bytes pack_glb_text(const std::string& text, const Bytes& bin) {
  Bytes js(text.begin(), text.end());
  pad4(js, ' ');
  Bytes b = bin;
  pad4(b, 0);
  Bytes out{'g', 'l', 'T', 'F'};
  put32(out, 2);
  put32(out, static_cast<std::uint32_t>(12 + 8 + js.size() + (b.empty() ? 0 : 8 + b.size())));
  put32(out, static_cast<std::uint32_t>(js.size()));
  put32(out, 0x4E4F534A);
  out.insert(out.end(), js.begin(), js.end());
  if (!b.empty()) {
    put32(out, static_cast<std::uint32_t>(b.size()));
    put32(out, 0x004E4942);
    out.insert(out.end(), b.begin(), b.end());
  }
  return out;
}

Bytes pack_glb(const Asset& a) { return pack_glb(a.json, a.bin); }

Asset read_self_contained(const fs::path& file) {
  Bytes raw = read_file(file);
  json j;
  Bytes glb_bin;
  if (auto glb = parse_glb(raw)) {
    j = glb->json;
    glb_bin = glb->bin;
  } else {
    j = json::parse(raw.begin(), raw.end());
  }
  const fs::path base = file.parent_path();
  std::vector<Bytes> buffers = resolve_buffers(j, glb_bin, base);
  Asset a;
  std::vector<std::size_t> start;
  for (const Bytes& b : buffers) {
    start.push_back(a.bin.size());
    a.bin.insert(a.bin.end(), b.begin(), b.end());
    pad4(a.bin, 0);
  }
  for (auto& v : j["bufferViews"]) {
    std::size_t buffer = v.value("buffer", 0);
    v["buffer"] = 0;
    v["byteOffset"] = v.value("byteOffset", std::size_t{0}) + start.at(buffer);
  }
  if (j.contains("images")) {
    for (auto& img : j["images"]) {
      if (!img.contains("uri")) continue;
      std::string uri = img["uri"];
      Bytes bytes = uri.rfind("data:", 0) == 0 ? data_uri_bytes(uri) : read_file(base / uri);
      std::string mime =
          uri.find(".jpg") != std::string::npos || uri.find("jpeg") != std::string::npos
              ? "image/jpeg"
              : "image/png";
      img.erase("uri");
      img["mimeType"] = mime;
      img["bufferView"] = j["bufferViews"].size();
      j["bufferViews"].push_back(
          {{"buffer", 0}, {"byteOffset", a.bin.size()}, {"byteLength", bytes.size()}});
      a.bin.insert(a.bin.end(), bytes.begin(), bytes.end());
      pad4(a.bin, 0);
    }
  }
  j["buffers"] = json::array({{{"byteLength", a.bin.size()}}});
  a.json = std::move(j);
  return a;
}

int component_size(int component_type) {
  switch (component_type) {
    case 5120:
    case 5121:
      return 1;
    case 5122:
    case 5123:
      return 2;
    case 5125:
    case 5126:
      return 4;
  }
  throw std::runtime_error("bad componentType");
}

int component_count(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4" || type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  throw std::runtime_error("bad accessor type " + type);
}

std::size_t element_offset(const Asset& asset, int a, std::size_t i) {
  const json& acc = asset.json["accessors"].at(a);
  const json& view = asset.json["bufferViews"].at(acc.at("bufferView").get<int>());
  std::size_t elem =
      static_cast<std::size_t>(component_size(acc["componentType"]) * component_count(acc["type"]));
  std::size_t stride = view.value("byteStride", elem);
  return view.value("byteOffset", std::size_t{0}) + acc.value("byteOffset", std::size_t{0}) +
         i * stride;
}

float read_float(const Asset& asset, int a, std::size_t i, int component) {
  float v = 0;
  std::memcpy(&v, asset.bin.data() + element_offset(asset, a, i) + 4 * component, 4);
  return v;
}

void write_float(Asset& asset, int a, std::size_t i, int component, float value) {
  std::memcpy(asset.bin.data() + element_offset(asset, a, i) + 4 * component, &value, 4);
}

Bytes view_bytes(const json& j, const std::vector<Bytes>& buffers, int view) {
  const json& v = j["bufferViews"].at(view);
  const Bytes& buf = buffers.at(v.value("buffer", 0));
  std::size_t off = v.value("byteOffset", std::size_t{0}), len = v.at("byteLength");
  if (off + len > buf.size()) throw std::runtime_error("buffer view out of range");
  return Bytes(buf.begin() + static_cast<long>(off), buf.begin() + static_cast<long>(off + len));
}

Bytes accessor_bytes(const json& j, const std::vector<Bytes>& buffers, int a) {
  const json& acc = j["accessors"].at(a);
  std::size_t csize = static_cast<std::size_t>(component_size(acc["componentType"]));
  std::size_t elem = csize * static_cast<std::size_t>(component_count(acc["type"]));
  std::size_t count = acc.at("count");
  Bytes out(count * elem, 0);
  if (acc.contains("bufferView")) {
    Bytes view = view_bytes(j, buffers, acc["bufferView"]);
    std::size_t stride = j["bufferViews"][acc["bufferView"].get<int>()].value("byteStride", elem);
    std::size_t base = acc.value("byteOffset", std::size_t{0});
    for (std::size_t i = 0; i < count; ++i) {
      if (base + i * stride + elem > view.size()) throw std::runtime_error("accessor out of range");
      std::memcpy(out.data() + i * elem, view.data() + base + i * stride, elem);
    }
  }
  if (acc.contains("sparse")) {
    const json& sp = acc["sparse"];
    std::size_t n = sp.at("count");
    Bytes idx = view_bytes(j, buffers, sp["indices"]["bufferView"]);
    Bytes val = view_bytes(j, buffers, sp["values"]["bufferView"]);
    std::size_t ioff = sp["indices"].value("byteOffset", std::size_t{0});
    std::size_t voff = sp["values"].value("byteOffset", std::size_t{0});
    std::size_t isize = static_cast<std::size_t>(component_size(sp["indices"]["componentType"]));
    for (std::size_t k = 0; k < n; ++k) {
      std::uint32_t index = 0;
      std::memcpy(&index, idx.data() + ioff + k * isize, isize);
      if (index >= count) throw std::runtime_error("sparse index out of range");
      std::memcpy(out.data() + index * elem, val.data() + voff + k * elem, elem);
    }
  }
  return out;
}

std::string fnv_hex(const Bytes& bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::uint8_t b : bytes) h = (h ^ b) * 1099511628211ull;
  char buf[40];
  std::snprintf(buf, sizeof buf, "%zu:%016llx", bytes.size(), static_cast<unsigned long long>(h));
  return buf;
}

std::optional<RotationRef> first_rotation(const Asset& asset, bool float_output,
                                          std::size_t min_keys) {
  const json& j = asset.json;
  if (!j.contains("animations")) return std::nullopt;
  for (std::size_t ai = 0; ai < j["animations"].size(); ++ai) {
    const json& anim = j["animations"][ai];
    for (std::size_t ci = 0; ci < anim["channels"].size(); ++ci) {
      const json& ch = anim["channels"][ci];
      if (ch["target"].value("path", "") != "rotation") continue;
      RotationRef r;
      r.animation = static_cast<int>(ai);
      r.channel = static_cast<int>(ci);
      r.sampler = ch["sampler"];
      const json& s = anim["samplers"][r.sampler];
      r.input = s["input"];
      r.output = s["output"];
      r.interpolation = s.value("interpolation", "LINEAR");
      const json& in = j["accessors"][r.input];
      const json& out = j["accessors"][r.output];
      if (in.contains("sparse") || out.contains("sparse") || !in.contains("bufferView") ||
          !out.contains("bufferView"))
        continue;
      if (float_output && out["componentType"] != 5126) continue;
      if (in.value("count", std::size_t{0}) < min_keys) continue;
      return r;
    }
  }
  return std::nullopt;
}

}  // namespace rotclean::test
