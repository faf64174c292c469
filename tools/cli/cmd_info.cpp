// `rotclean info FILE [--json]`: what is in a file, for people or for scripts.
#include <iostream>
#include <memory>
#include <string>

#include "cli_util.hpp"
#include "commands.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/info.hpp"

namespace rotclean::cli {
namespace {

struct InfoArgs {
  std::string file;
  bool json = false;
};

int run_info(const InfoArgs& args) {
  const Document doc = load(args.file);
  print_warnings(args.file, doc.warnings);
  std::cout << (args.json ? info_json(doc) : info_text(doc));
  return 0;
}

}  // namespace

CLI::App* add_info_command(CLI::App& app, Handler& handler) {
  auto args = std::make_shared<InfoArgs>();
  auto* cmd = app.add_subcommand(
      "info",
      "Show animations, key rates, channels, sign flips, non-unit keys and skins of a file");
  cmd->add_option("FILE", args->file, "A .glb or .gltf file")->required();
  cmd->add_flag("--json", args->json, "Print JSON (stable names) instead of text");
  cmd->callback([&handler, args] { handler = [args] { return run_info(*args); }; });
  return cmd;
}

}  // namespace rotclean::cli
