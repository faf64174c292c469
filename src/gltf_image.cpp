#include "gltf_image.hpp"

#include <algorithm>
#include <filesystem>
#include <string_view>

#include "gltf_uri.hpp"

namespace rotclean::detail {
namespace fs = std::filesystem;

std::string sniff_mime(std::span<const std::uint8_t> b) {
  auto at = [&](std::size_t off, std::string_view sig) {
    return b.size() >= off + sig.size() &&
           std::equal(sig.begin(), sig.end(), b.begin() + std::ptrdiff_t(off),
                      [](char c, std::uint8_t u) { return std::uint8_t(c) == u; });
  };
  if (at(0, "\x89PNG\r\n\x1a\n")) return "image/png";
  if (at(0, "\xff\xd8\xff")) return "image/jpeg";
  if (at(0, "RIFF") && at(8, "WEBP")) return "image/webp";
  if (at(0, "\xabKTX 20\xbb\r\n\x1a\n")) return "image/ktx2";
  if (at(0, "DDS ")) return "image/vnd-ms.dds";
  if (at(4, "ftypavif") || at(4, "ftypavis")) return "image/avif";
  return {};
}

std::string mime_for_uri(const std::string& uri) {
  std::string ext = fs::path(uri_decode(uri)).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".webp") return "image/webp";
  if (ext == ".ktx2") return "image/ktx2";
  if (ext == ".dds") return "image/vnd-ms.dds";
  if (ext == ".avif") return "image/avif";
  return {};
}

std::string base64_encode(std::span<const std::uint8_t> in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    std::uint32_t v = std::uint32_t(in[i]) << 16 | std::uint32_t(in[i + 1]) << 8 | in[i + 2];
    for (int k = 3; k >= 0; --k) out += t[(v >> (6 * k)) & 63];
  }
  if (in.size() - i == 1) {
    std::uint32_t v = std::uint32_t(in[i]) << 16;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += "==";
  } else if (in.size() - i == 2) {
    std::uint32_t v = std::uint32_t(in[i]) << 16 | std::uint32_t(in[i + 1]) << 8;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

namespace {
int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}
}  // namespace

std::optional<DataUri> parse_data_uri(const std::string& uri) {
  if (!is_data_uri(uri)) return std::nullopt;
  const std::size_t comma = uri.find(',');
  if (comma == std::string::npos) return std::nullopt;
  const std::string head = uri.substr(5, comma - 5);
  const std::string tail = ";base64";
  if (head.size() < tail.size() || head.compare(head.size() - tail.size(), tail.size(), tail) != 0)
    return std::nullopt;
  DataUri out;
  out.mime = head.substr(0, head.find(';'));
  std::uint32_t acc = 0;
  int bits = 0;
  std::size_t i = comma + 1;
  for (; i < uri.size() && uri[i] != '='; ++i) {
    const int v = base64_value(uri[i]);
    if (v < 0) return std::nullopt;
    acc = (acc << 6) | std::uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.bytes.push_back(std::uint8_t((acc >> bits) & 0xff));
    }
  }
  for (; i < uri.size(); ++i)
    if (uri[i] != '=') return std::nullopt;
  return out;
}

}  // namespace rotclean::detail
