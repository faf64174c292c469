// `rotclean sweep`: the rate-distortion curve of one file. The clean pipeline (clean_document)
// runs once per error budget on a copy of the loaded document, and each point keeps what its
// report says: the rotation bytes and keys the file would hold, how many channels chose each
// encoding, and the error the final full-pose check measured. Nothing is written; the curve is
// printed as a table, JSON or an SVG (rotation bytes against budget, both axes logarithmic), so
// a user can choose a budget per project (README: "rotclean sweep").
//
// Every point is exactly what `rotclean clean --max-error-mm E` with the same options reports
// (same document, same pipeline). The source's reference evaluation is not shared between
// points: each clean_document evaluates it again (a cost of one full-pose pass per point).
#pragma once
#include <map>
#include <span>
#include <string>
#include <vector>

#include "rotclean/clean.hpp"
#include "rotclean/document.hpp"

namespace rotclean {

struct SweepPoint {
  double max_error_mm = 0.0;  // the budget asked for
  std::size_t rotation_bytes_out = 0;
  std::size_t keys_out = 0;
  // Channels per storage, as the report's table labels them: "float", "16", "8", or "qN"
  // (meshopt QUATERNION filter at N bits). Dropped channels count under `dropped` only.
  std::map<std::string, std::size_t> encodings;
  std::size_t constant = 0;    // channels collapsed to one value (counted in `encodings` too)
  std::size_t dropped = 0;     // channels removed (--drop-rest)
  double max_object_mm = 0.0;  // measured by the final check (the report's totals)
  std::size_t nodes_over_budget = 0;  // nodes the final check found over their bound
  double seconds = 0.0;               // wall time of this point's clean_document
};

struct SweepResult {
  std::string input;
  CleanOptions options;  // max_error_mm is each point's own
  std::size_t channels = 0;
  std::size_t rotation_bytes_in = 0;
  std::size_t keys_in = 0;
  std::vector<SweepPoint> points;     // by budget, ascending
  std::vector<std::string> warnings;  // the loader's and the pipeline's, each once
};

// The budgets `rotclean sweep` uses without --errors, in millimetres.
std::vector<double> default_sweep_errors();

// Cleans a copy of `doc` at every budget of `errors_mm` (sorted ascending, repeats removed; each
// must be a positive number, else UsageError) with `options` otherwise unchanged.
SweepResult sweep(const Document& doc, const CleanOptions& options,
                  std::span<const double> errors_mm);

// The curve as JSON (stable names; see README), as a text table, and as an SVG picture.
std::string sweep_json(const SweepResult& result);
std::string sweep_table(const SweepResult& result);
struct SweepSvgOptions {
  std::string title;  // empty: "rotclean sweep: INPUT"
};
std::string sweep_svg(const SweepResult& result, const SweepSvgOptions& options = {});

}  // namespace rotclean
