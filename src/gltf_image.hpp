// Image bytes as the writer moves them between containers (a .glb embeds them, a .gltf may keep
// them as data: URIs or files): their real type by signature, a type by file name as the
// fallback, and base64 data: URIs both ways. Images are never decoded.
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace rotclean::detail {

// The image format its bytes are, by their signatures (PNG, JPEG, WebP, KTX2, DDS, AVIF); "" if
// none matches. A .glb must tag an embedded image with its real type, and a file name may lie
// (a JPEG saved as .png is common, and browsers load it, so .gltf files carry it unnoticed).
std::string sniff_mime(std::span<const std::uint8_t> bytes);
// The image type a file name's extension suggests ("" when unknown).
std::string mime_for_uri(const std::string& uri);

std::string base64_encode(std::span<const std::uint8_t> bytes);

struct DataUri {
  std::string mime;  // the media type as written ("" when the URI names none)
  std::vector<std::uint8_t> bytes;
};
// A base64 data: URI decoded; nullopt for any other URI or malformed base64.
std::optional<DataUri> parse_data_uri(const std::string& uri);

}  // namespace rotclean::detail
