// The JSONL report of a batch: one object per planned file ("type": "file") in plan order, then one
// summary object ("type": "summary"). Field names are stable; scripts (and the shard-merging
// recipe in the README) read them.
#pragma once
#include <filesystem>
#include <string>

#include "rotclean/batch.hpp"

namespace rotclean::batch_detail {

std::string report_line(const FileResult& result);
std::string summary_line(const BatchSummary& summary, const Shard& shard);
// The whole report, written atomically. Throws OutputError.
void write_report(const std::filesystem::path& file, const BatchSummary& summary,
                  const Shard& shard);

}  // namespace rotclean::batch_detail
