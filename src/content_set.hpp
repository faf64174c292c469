// Distinct byte contents, as the writer deduplicates accessors, without copying them: a 128-bit
// fingerprint finds the candidates and a byte comparison decides. The byte ranges inserted must
// outlive the set (they point into tracks the caller keeps).
#pragma once
#include <algorithm>
#include <array>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "fingerprint.hpp"
#include "rotclean/shared_array.hpp"

namespace rotclean::detail {

template <class T>
std::span<const unsigned char> bytes_of(std::span<const T> v) {
  return {reinterpret_cast<const unsigned char*>(v.data()), v.size_bytes()};
}
template <class T>
std::span<const unsigned char> bytes_of(const std::vector<T>& v) {
  return bytes_of(std::span<const T>(v));
}
template <class T>
std::span<const unsigned char> bytes_of(const SharedArray<T>& v) {
  return bytes_of(std::span<const T>(v));
}

// Two arrays bit for bit (a float's -0 is not its +0 here).
template <class A, class B>
bool same_bytes(const A& a, const B& b) {
  return std::ranges::equal(bytes_of(a), bytes_of(b));
}

class ContentSet {
 public:
  using Parts = std::array<std::span<const unsigned char>, 3>;

  // The fingerprint insert() files a content under: computed once, it serves several sets.
  static std::string key(const std::string& header, const Parts& parts) {
    Fingerprint f;
    f.add(header.data(), header.size());
    for (const auto& p : parts) {
      f.add(p.size());
      f.add(p.data(), p.size());
    }
    return f.bytes();
  }

  // True when no content with this header and these parts was inserted before.
  bool insert(const std::string& header, const Parts& parts) {
    return insert(key(header, parts), header, parts);
  }
  bool insert(const std::string& key, const std::string& header, const Parts& parts) {
    std::vector<Entry>& same = entries_[key];
    for (const Entry& e : same)
      if (e.header == header &&
          std::equal(e.parts.begin(), e.parts.end(), parts.begin(),
                     [](const auto& a, const auto& b) { return std::ranges::equal(a, b); }))
        return false;
    same.push_back({header, parts});
    return true;
  }

 private:
  struct Entry {
    std::string header;
    Parts parts;
  };
  std::map<std::string, std::vector<Entry>> entries_;
};

}  // namespace rotclean::detail
