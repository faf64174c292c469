// The rotclean subcommands. Each add_*_command registers its flags on `app` and returns the
// subcommand; main() runs the one the user chose. Handlers return the process exit code
// (0 success, 1 bad input or failed output, 2 usage error).
#pragma once
#include <CLI/CLI.hpp>
#include <functional>

namespace rotclean::cli {

using Handler = std::function<int()>;

CLI::App* add_clean_command(CLI::App& app, Handler& handler);
CLI::App* add_info_command(CLI::App& app, Handler& handler);
CLI::App* add_diff_command(CLI::App& app, Handler& handler);
CLI::App* add_batch_command(CLI::App& app, Handler& handler);
CLI::App* add_sweep_command(CLI::App& app, Handler& handler);

}  // namespace rotclean::cli
