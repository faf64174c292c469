#include "batch_report.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "batch_sidecar.hpp"
#include "rotclean/version.hpp"

namespace rotclean::batch_detail {

std::string report_line(const FileResult& r) {
  nlohmann::ordered_json j;
  j["type"] = "file";
  j["input"] = r.file.input.generic_string();
  j["relative"] = r.file.relative.generic_string();
  j["output"] = r.file.output.generic_string();
  j["status"] = to_string(r.status);
  j["error"] = r.error.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.error);
  if (r.has_totals) {
    j["animations"] = r.totals.animations;
    j["channels"] = r.totals.channels;
    j["keys_in"] = r.totals.keys_in;
    j["keys_out"] = r.totals.keys_out;
    j["flips_fixed"] = r.totals.flips_fixed;
    j["normalized"] = r.totals.normalized;
    j["max_angle_deg"] = r.totals.max_angle_deg;
    j["max_object_mm"] = r.totals.max_object_mm;
    j["rotation_bytes_in"] = r.totals.rotation_bytes_in;
    j["rotation_bytes_out"] = r.totals.rotation_bytes_out;
    j["nodes_over_budget"] = r.totals.nodes_over_budget;
    j["errors_bounded"] = r.totals.errors_bounded;
  }
  if (r.status == FileStatus::Cleaned) j["warnings"] = r.warnings;  // array of strings
  j["seconds"] = r.seconds;
  return j.dump();
}

std::string summary_line(const BatchSummary& s, const Shard& shard) {
  std::size_t keys_in = 0, keys_out = 0, bytes_in = 0, bytes_out = 0, over = 0;
  double max_angle = 0.0, max_mm = 0.0;
  for (const auto& f : s.files) {
    if (!f.has_totals) continue;
    keys_in += f.totals.keys_in;
    keys_out += f.totals.keys_out;
    bytes_in += f.totals.rotation_bytes_in;
    bytes_out += f.totals.rotation_bytes_out;
    over += f.totals.nodes_over_budget;
    max_angle = std::max(max_angle, f.totals.max_angle_deg);
    max_mm = std::max(max_mm, f.totals.max_object_mm);
  }
  nlohmann::ordered_json j;
  j["type"] = "summary";
  j["version"] = kVersion;
  j["files"] = s.files.size();
  j["cleaned"] = s.cleaned;
  j["skipped"] = s.skipped;
  j["failed"] = s.failed;
  j["not_run"] = s.not_run;
  j["interrupted"] = s.interrupted;
  j["shard"] = std::to_string(shard.index) + "/" + std::to_string(shard.count);
  j["jobs"] = s.jobs;
  j["keys_in"] = keys_in;
  j["keys_out"] = keys_out;
  j["max_angle_deg"] = max_angle;
  j["max_object_mm"] = max_mm;
  j["rotation_bytes_in"] = bytes_in;
  j["rotation_bytes_out"] = bytes_out;
  j["nodes_over_budget"] = over;
  j["seconds"] = s.seconds;
  return j.dump();
}

void write_report(const std::filesystem::path& file, const BatchSummary& s, const Shard& shard) {
  std::string text;
  for (const auto& f : s.files) text += report_line(f) + "\n";
  text += summary_line(s, shard) + "\n";
  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  write_atomically(file, text);
}

}  // namespace rotclean::batch_detail
