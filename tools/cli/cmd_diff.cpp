// Placeholder until the diff command lands.
#include <iostream>

#include "commands.hpp"

namespace rotclean::cli {

CLI::App* add_diff_command(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("diff", "(not implemented yet)");
  cmd->callback([&handler] {
    handler = [] {
      std::cerr << "rotclean diff: not implemented yet\n";
      return 2;
    };
  });
  return cmd;
}

}  // namespace rotclean::cli
