// GLB parsing and writing (see glb.hpp). Lengths are little-endian uint32; the spec requires a
// little-endian host for direct reads, which we avoid by decoding bytes explicitly.
#include "glb.hpp"

#include <cstring>

namespace rotclean::detail {
namespace {

constexpr std::uint32_t kJsonChunk = 0x4E4F534A;  // "JSON"
constexpr std::uint32_t kBinChunk = 0x004E4942;   // "BIN\0"

std::uint32_t u32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = std::uint8_t(v >> (8 * i));
}

}  // namespace

bool has_glb_magic(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
}

GlbParts parse_glb(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 12)
    throw GlbError("truncated GLB: " + std::to_string(bytes.size()) +
                   " bytes, shorter than the 12-byte header");
  if (!has_glb_magic(bytes)) throw GlbError("not a GLB file (bad magic)");
  const std::uint32_t version = u32(bytes.data() + 4);
  if (version == 1)
    throw GlbError("GLB version 1: glTF 1.0 is not supported: rotclean reads glTF 2.0");
  if (version != 2) throw GlbError("GLB version " + std::to_string(version) + ", expected 2");
  const std::uint64_t length = u32(bytes.data() + 8);
  if (length > bytes.size())
    throw GlbError("truncated GLB: header declares " + std::to_string(length) +
                   " bytes, the file has " + std::to_string(bytes.size()));
  if (length < bytes.size())
    throw GlbError("garbled GLB: header declares " + std::to_string(length) +
                   " bytes, the file has " + std::to_string(bytes.size()) +
                   " (the length must equal the file's)");
  if (length < 20)
    throw GlbError("garbled GLB: declared length " + std::to_string(length) +
                   " leaves no room for the JSON chunk");
  GlbParts parts;
  bool have_json = false;
  std::uint64_t pos = 12;
  while (pos < length) {
    if (length - pos < 8)
      throw GlbError("garbled GLB: truncated chunk header at byte " + std::to_string(pos));
    const std::uint64_t chunk_length = u32(bytes.data() + pos);
    const std::uint32_t type = u32(bytes.data() + pos + 4);
    pos += 8;
    if (chunk_length > length - pos)
      throw GlbError("truncated GLB: chunk at byte " + std::to_string(pos - 8) + " declares " +
                     std::to_string(chunk_length) + " bytes, only " + std::to_string(length - pos) +
                     " remain");
    const std::uint8_t* data = bytes.data() + pos;
    if (!have_json) {
      if (type != kJsonChunk) throw GlbError("garbled GLB: the first chunk is not JSON");
      if (chunk_length == 0) throw GlbError("garbled GLB: empty JSON chunk");
      parts.json = std::string_view(reinterpret_cast<const char*>(data), chunk_length);
      have_json = true;
    } else if (type == kBinChunk && !parts.bin) {
      parts.bin = std::span<const std::uint8_t>(data, chunk_length);
    }
    // Other chunk types are skipped, as the spec requires.
    if (chunk_length % 4 != 0)
      throw GlbError("garbled GLB: chunk at byte " + std::to_string(pos - 8) + " has length " +
                     std::to_string(chunk_length) + ", not a multiple of 4 (chunks are padded)");
    pos += chunk_length;
  }
  if (!have_json) throw GlbError("garbled GLB: no JSON chunk");
  return parts;
}

GlbFrame glb_frame(std::string_view json, std::size_t bin_size, bool with_bin) {
  const std::size_t json_len = (json.size() + 3) & ~std::size_t(3);
  const std::size_t bin_len = (bin_size + 3) & ~std::size_t(3);
  const std::size_t total = 12 + 8 + json_len + (with_bin ? 8 + bin_len : 0);
  if (total > 0xFFFFFFFFull) throw GlbError("the output exceeds the 4 GiB GLB limit");
  GlbFrame f;
  f.head.assign(20 + json_len + (with_bin ? 8 : 0), 0);
  std::uint8_t* p = f.head.data();
  std::memcpy(p, "glTF", 4);
  put_u32(p + 4, 2);
  put_u32(p + 8, std::uint32_t(total));
  put_u32(p + 12, std::uint32_t(json_len));
  put_u32(p + 16, kJsonChunk);
  if (!json.empty()) std::memcpy(p + 20, json.data(), json.size());
  std::memset(p + 20 + json.size(), ' ', json_len - json.size());
  if (with_bin) {
    put_u32(p + 20 + json_len, std::uint32_t(bin_len));
    put_u32(p + 24 + json_len, kBinChunk);
    f.tail_zeros = bin_len - bin_size;
  }
  return f;
}

std::vector<std::uint8_t> make_glb(std::string_view json, std::span<const std::uint8_t> bin,
                                   bool with_bin) {
  GlbFrame f = glb_frame(json, bin.size(), with_bin);
  std::vector<std::uint8_t> out = std::move(f.head);
  if (with_bin) {
    out.insert(out.end(), bin.begin(), bin.end());
    out.insert(out.end(), f.tail_zeros, 0);
  }
  return out;
}

}  // namespace rotclean::detail
