// Placeholder until the batch command lands.
#include <iostream>

#include "commands.hpp"

namespace rotclean::cli {

CLI::App* add_batch_command(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("batch", "(not implemented yet)");
  cmd->callback([&handler] {
    handler = [] {
      std::cerr << "rotclean batch: not implemented yet\n";
      return 2;
    };
  });
  return cmd;
}

}  // namespace rotclean::cli
