// A 128-bit fingerprint of bytes: two independent 64-bit multiply-xorshift lanes, eight bytes at
// a time. For caches that would otherwise key on (or compare) large buffers; not cryptographic,
// so a caller that must be exact confirms a match byte for byte (the writer does).
#pragma once
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>

namespace rotclean::detail {

struct Fingerprint {
  std::uint64_t a = 0x9E3779B97F4A7C15ull, b = 0xC2B2AE3D27D4EB4Full;

  void add(std::uint64_t w) {
    a = (a ^ w) * 0xFF51AFD7ED558CCDull;
    a ^= a >> 33;
    b = (b + w) * 0xC4CEB9FE1A85EC53ull;
    b ^= b >> 29;
  }
  void add(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    std::size_t k = 0;
    for (; k + 8 <= bytes; k += 8) {  // a fixed-size copy is one load, not a call
      std::uint64_t w;
      std::memcpy(&w, p + k, 8);
      add(w);
    }
    if (k < bytes) {  // the tail, zero-padded
      std::uint64_t w = 0;
      std::memcpy(&w, p + k, bytes - k);
      add(w);
    }
  }
  // The two lanes as 16 bytes, for a map key.
  std::string bytes() const {
    std::string s(16, '\0');
    std::memcpy(s.data(), &a, 8);
    std::memcpy(s.data() + 8, &b, 8);
    return s;
  }
  bool operator==(const Fingerprint&) const = default;
};

}  // namespace rotclean::detail
