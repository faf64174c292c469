// Sidecar files for --skip-unchanged, and the atomic text write the batch uses for them and for
// its report.
#include "batch_sidecar.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "rotclean/error.hpp"

namespace rotclean::batch_detail {
namespace fs = std::filesystem;

namespace {

std::string hex(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::optional<std::uint64_t> from_hex(const std::string& s) {
  if (s.size() != 16 || s.find_first_not_of("0123456789abcdef") != std::string::npos)
    return std::nullopt;
  return std::stoull(s, nullptr, 16);
}

}  // namespace

fs::path sidecar_path(const fs::path& output) {
  fs::path p = output;
  p += ".rotclean.json";
  return p;
}

std::optional<Sidecar> read_sidecar(const fs::path& output) {
  std::ifstream in(sidecar_path(output), std::ios::binary);
  if (!in) return std::nullopt;
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::nullopt;
  try {
    Sidecar s;
    s.version = j.at("version").get<std::string>();
    s.options = j.at("options").get<std::string>();
    auto in_hash = from_hex(j.at("input_hash").get<std::string>());
    auto out_hash = from_hex(j.at("output_hash").get<std::string>());
    if (!in_hash || !out_hash) return std::nullopt;
    s.input_hash = *in_hash;
    s.output_hash = *out_hash;
    const auto& t = j.at("totals");
    s.totals.animations = t.at("animations").get<std::size_t>();
    s.totals.channels = t.at("channels").get<std::size_t>();
    s.totals.keys_in = t.at("keys_in").get<std::size_t>();
    s.totals.keys_out = t.at("keys_out").get<std::size_t>();
    s.totals.flips_fixed = t.at("flips_fixed").get<std::size_t>();
    s.totals.normalized = t.at("normalized").get<std::size_t>();
    s.totals.max_angle_deg = t.at("max_angle_deg").get<double>();
    s.totals.max_object_mm = t.at("max_object_mm").get<double>();
    s.totals.errors_bounded = t.value("errors_bounded", false);  // absent before 0.1.0's bound
    return s;
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

void write_atomically(const fs::path& file, const std::string& text) {
  // Unique per process and per call, so concurrent writers never share a temporary file.
  static std::atomic<unsigned> counter{0};
  fs::path tmp = file;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw OutputError(file.string() + ": cannot write the file");
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw OutputError(file.string() + ": cannot write the file: " + ec.message());
  }
}

void write_sidecar(const fs::path& output, const Sidecar& s) {
  nlohmann::ordered_json j;
  j["tool"] = "rotclean";
  j["version"] = s.version;
  j["options"] = s.options;
  j["input_hash"] = hex(s.input_hash);
  j["output_hash"] = hex(s.output_hash);
  j["totals"] = {{"animations", s.totals.animations},
                 {"channels", s.totals.channels},
                 {"keys_in", s.totals.keys_in},
                 {"keys_out", s.totals.keys_out},
                 {"flips_fixed", s.totals.flips_fixed},
                 {"normalized", s.totals.normalized},
                 {"max_angle_deg", s.totals.max_angle_deg},
                 {"max_object_mm", s.totals.max_object_mm},
                 {"errors_bounded", s.totals.errors_bounded}};
  write_atomically(sidecar_path(output), j.dump(2) + "\n");
}

void remove_sidecar(const fs::path& output) {
  std::error_code ec;
  fs::remove(sidecar_path(output), ec);
}

}  // namespace rotclean::batch_detail
