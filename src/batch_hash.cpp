// Stable hashes for `batch`: FNV-1a 64 with a splitmix64 finalizer. "Stable" is the point: the
// same bytes hash the same on every machine, compiler and run, because shards on different
// machines and sidecars from earlier runs are compared against each other.
#include <cstring>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "rotclean/batch.hpp"
#include "rotclean/error.hpp"

namespace rotclean {
namespace fs = std::filesystem;

namespace {

constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ull;
constexpr std::uint64_t kFnvPrime = 0x100000001b3ull;

std::uint64_t fnv1a(const std::uint8_t* data, std::size_t size, std::uint64_t h) {
  for (std::size_t i = 0; i < size; ++i) {
    h ^= data[i];
    h *= kFnvPrime;
  }
  return h;
}

// FNV-1a's low bits mix poorly (they pick the shard by modulo): finish with splitmix64.
std::uint64_t finalize(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

bool read_file(const fs::path& file, std::vector<std::uint8_t>& bytes) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return !in.bad();
}

std::string percent_decode(const std::string& uri) {
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    auto hex = [](char c) -> int {
      if (c >= '0' && c <= '9') return c - '0';
      if (c >= 'a' && c <= 'f') return c - 'a' + 10;
      if (c >= 'A' && c <= 'F') return c - 'A' + 10;
      return -1;
    };
    if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
      out.push_back(static_cast<char>(hex(uri[i + 1]) * 16 + hex(uri[i + 2])));
      i += 2;
    } else {
      out.push_back(uri[i]);
    }
  }
  return out;
}

// The glTF JSON of a .gltf or .glb (its first chunk); nullopt when it is neither.
std::optional<nlohmann::json> gltf_json(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() >= 20 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
    std::uint32_t length = 0, type = 0;
    std::memcpy(&length, bytes.data() + 12, 4);
    std::memcpy(&type, bytes.data() + 16, 4);
    if (type != 0x4E4F534Au || length > bytes.size() - 20) return std::nullopt;
    auto j = nlohmann::json::parse(bytes.begin() + 20, bytes.begin() + 20 + length, nullptr, false);
    if (j.is_discarded()) return std::nullopt;
    return j;
  }
  auto j = nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
  if (j.is_discarded()) return std::nullopt;
  return j;
}

}  // namespace

std::uint64_t stable_hash(std::span<const std::uint8_t> bytes, std::uint64_t seed) {
  return finalize(fnv1a(bytes.data(), bytes.size(), kFnvOffset ^ seed));
}

std::uint64_t stable_hash(const std::string& text, std::uint64_t seed) {
  return stable_hash(std::span<const std::uint8_t>(
                         reinterpret_cast<const std::uint8_t*>(text.data()), text.size()),
                     seed);
}

std::uint64_t shard_hash(const fs::path& relative) {
  return stable_hash(relative.lexically_normal().generic_string());
}

bool in_shard(const fs::path& relative, const Shard& shard) {
  return shard_hash(relative) % static_cast<std::uint64_t>(shard.count) ==
         static_cast<std::uint64_t>(shard.index - 1);
}

Shard parse_shard(const std::string& text) {
  auto slash = text.find('/');
  auto bad = [&] {
    return UsageError("--shard wants K/N with 1 <= K <= N (1-based), got '" + text + "'");
  };
  if (slash == std::string::npos) throw bad();
  auto number = [&](const std::string& s) {
    if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos)
      throw bad();
    return std::stoi(s);
  };
  Shard shard{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (shard.count < 1 || shard.index < 1 || shard.index > shard.count) throw bad();
  return shard;
}

std::uint64_t input_content_hash(const fs::path& file) {
  std::vector<std::uint8_t> bytes;
  if (!read_file(file, bytes)) throw InputError(file.string() + ": cannot read the file");
  // Chain: the main file, then each external resource by URI and content. A data: URI is already
  // part of the main file's bytes.
  std::uint64_t h = fnv1a(bytes.data(), bytes.size(), kFnvOffset);
  if (auto json = gltf_json(bytes)) {
    std::vector<std::uint8_t> resource;
    for (const char* key : {"buffers", "images"}) {
      auto it = json->find(key);
      if (it == json->end() || !it->is_array()) continue;
      for (const auto& item : *it) {
        if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) continue;
        std::string uri = item["uri"].get<std::string>();
        if (uri.rfind("data:", 0) == 0) continue;
        h = fnv1a(reinterpret_cast<const std::uint8_t*>(uri.data()), uri.size(), h ^ 0x55);
        if (read_file(file.parent_path() / percent_decode(uri), resource)) {
          h = fnv1a(resource.data(), resource.size(), h);
        } else {
          h ^= 0xdeadbeefull;  // missing: differs from any content
        }
      }
    }
  }
  return finalize(h);
}

}  // namespace rotclean
