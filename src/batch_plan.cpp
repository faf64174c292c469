// Which files a batch cleans and where each one goes: discovery, relative paths, output mapping,
// de-duplication, collisions, ordering and sharding. Everything here is deterministic: the plan
// depends only on the file names, never on directory iteration order.
#include <algorithm>
#include <map>
#include <set>

#include "rotclean/batch.hpp"
#include "rotclean/error.hpp"

namespace rotclean {
namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  for (char& c : s)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return s;
}

bool is_gltf_name(const fs::path& p) {
  auto ext = lower(p.extension().string());
  return ext == ".gltf" || ext == ".glb";
}

fs::path absolute_normal(const fs::path& p) {
  std::error_code ec;
  fs::path a = fs::absolute(p, ec);
  return (ec ? p : a).lexically_normal();
}

// `p` below `root` (both absolute and normal), or empty when it is not below it.
fs::path below(const fs::path& p, const fs::path& root) {
  fs::path rel = p.lexically_relative(root);
  if (rel.empty() || rel == "." || *rel.begin() == "..") return {};
  return rel;
}

fs::path output_for(const fs::path& output_dir, const fs::path& relative, OutputFormat format) {
  fs::path out = output_dir / relative;
  if (format == OutputFormat::Glb) out.replace_extension(".glb");
  if (format == OutputFormat::Gltf) out.replace_extension(".gltf");
  return out;
}

// Every glTF file under `root`, skipping the output folder when it lies inside.
void discover(const fs::path& root, const fs::path& output_canonical,
              std::vector<BatchFile>& files) {
  std::error_code ec;
  auto options = fs::directory_options::skip_permission_denied;
  fs::recursive_directory_iterator it(root, options, ec), end;
  if (ec) throw UsageError(root.string() + ": cannot read the folder: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) break;
    const auto& entry = *it;
    std::error_code type_ec;
    if (entry.is_directory(type_ec)) {
      if (!output_canonical.empty() &&
          fs::weakly_canonical(entry.path(), type_ec) == output_canonical)
        it.disable_recursion_pending();
      continue;
    }
    if (!entry.is_regular_file(type_ec) || !is_gltf_name(entry.path())) continue;
    BatchFile f;
    f.input = entry.path();
    f.relative = entry.path().lexically_relative(root);
    files.push_back(std::move(f));
  }
  if (ec) throw UsageError(root.string() + ": cannot read the folder: " + ec.message());
}

// An input folder (discovered) or file; its folder joins `roots`.
void add_input(const fs::path& input, const fs::path& output_canonical,
               std::vector<BatchFile>& files, std::vector<fs::path>& roots) {
  std::error_code ec;
  if (fs::is_directory(input, ec)) {
    if (!output_canonical.empty() && fs::weakly_canonical(input, ec) == output_canonical)
      throw UsageError(input.string() + ": the output folder cannot be the input folder");
    discover(input, output_canonical, files);
    roots.push_back(absolute_normal(input));
  } else if (fs::is_regular_file(input, ec)) {
    if (!is_gltf_name(input)) throw UsageError(input.string() + ": not a .gltf or .glb file");
    BatchFile f;
    f.input = input;
    f.relative = input.filename();
    files.push_back(std::move(f));
  } else {
    throw UsageError(input.string() + ": no such file or folder");
  }
}

// A listed file, mirrored by its path below the first input folder holding it, else below
// `base`; what is wrong with it becomes its planning error.
BatchFile listed_file(const fs::path& listed, const std::vector<fs::path>& roots,
                      const fs::path& base) {
  std::error_code ec;
  BatchFile f;
  f.input = listed;
  fs::path abs = absolute_normal(listed);
  for (const auto& root : roots)
    if (f.relative = below(abs, root); !f.relative.empty()) break;
  if (f.relative.empty()) f.relative = below(abs, base);
  if (f.relative.empty()) {
    f.relative = listed.filename();
    f.planning_error = listed.string() + ": is not below " + base.string() +
                       " (listed files are mirrored by their path below --base)";
  } else if (!is_gltf_name(listed)) {
    f.planning_error = listed.string() + ": not a .gltf or .glb file";
  } else if (!fs::is_regular_file(listed, ec)) {
    f.planning_error = listed.string() + ": no such file";
  }
  return f;
}

// Every file's output, then the files in the order of their relative paths.
void map_outputs(std::vector<BatchFile>& files, const BatchOptions& options) {
  for (auto& f : files) {
    f.relative = f.relative.lexically_normal();
    f.output = output_for(options.output_dir, f.relative, options.format);
  }
  std::sort(files.begin(), files.end(), [](const BatchFile& a, const BatchFile& b) {
    auto ra = a.relative.generic_string(), rb = b.relative.generic_string();
    if (ra != rb) return ra < rb;
    return a.input.generic_string() < b.input.generic_string();
  });
}

// The same input twice (a folder and a listed file, say) is cleaned once; two inputs that map
// to one output: the first in order keeps it, the others fail. Decided before sharding, so every
// machine decides the same.
std::vector<BatchFile> deduplicate(std::vector<BatchFile>& files) {
  std::set<fs::path> seen_inputs;
  std::map<fs::path, fs::path> output_owner;
  std::vector<BatchFile> unique;
  for (auto& f : files) {
    if (!seen_inputs.insert(absolute_normal(f.input)).second) continue;
    if (f.planning_error.empty()) {
      auto [it, inserted] = output_owner.emplace(absolute_normal(f.output), f.input);
      if (!inserted)
        f.planning_error = f.input.string() + ": its output " + f.output.string() +
                           " is already the output of " + it->second.string();
    }
    unique.push_back(std::move(f));
  }
  return unique;
}

}  // namespace

std::vector<BatchFile> plan_batch(const BatchOptions& options) {
  if (options.output_dir.empty()) throw UsageError("batch needs an output folder (-o DIR)");
  if (options.inputs.empty() && options.listed.empty())
    throw UsageError("batch needs input folders or files, or --files-from");
  std::error_code ec;
  fs::path output_canonical;
  if (fs::is_directory(options.output_dir, ec))
    output_canonical = fs::weakly_canonical(options.output_dir, ec);

  std::vector<BatchFile> files;
  std::vector<fs::path> roots;  // absolute, normal input folders (for listed files)
  for (const auto& input : options.inputs) add_input(input, output_canonical, files, roots);

  fs::path base =
      absolute_normal(options.base_dir.empty() ? fs::current_path(ec) : options.base_dir);
  for (const auto& listed : options.listed) files.push_back(listed_file(listed, roots, base));

  map_outputs(files, options);
  std::vector<BatchFile> unique = deduplicate(files);

  std::vector<BatchFile> planned;
  for (auto& f : unique)
    if (in_shard(f.relative, options.shard)) planned.push_back(std::move(f));
  return planned;
}

}  // namespace rotclean
