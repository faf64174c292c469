// URI helpers of the glTF io module: data: URIs, and the percent-encoding of relative URIs
// (glTF stores them encoded; the file system wants them decoded).
#pragma once
#include <cctype>
#include <string>

namespace rotclean::detail {

inline bool is_data_uri(const std::string& uri) { return uri.rfind("data:", 0) == 0; }

inline std::string uri_decode(const std::string& uri) {
  auto hex = [](char c) {
    return std::isdigit(uint8_t(c)) ? c - '0' : (std::tolower(c) - 'a' + 10);
  };
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(uint8_t(uri[i + 1])) &&
        std::isxdigit(uint8_t(uri[i + 2]))) {
      out += char(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

// Percent-encodes everything but unreserved characters and '/'.
inline std::string uri_encode(const std::string& path) {
  static const char* digits = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : path) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~' || c == '/') {
      out += char(c);
    } else {
      out += '%';
      out += digits[c >> 4];
      out += digits[c & 15];
    }
  }
  return out;
}

}  // namespace rotclean::detail
