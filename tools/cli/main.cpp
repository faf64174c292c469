// rotclean: the command line. main() only wires CLI11 to the subcommands and maps errors to exit
// codes: 0 success, 1 bad input or failed output (InputError, OutputError), 2 usage errors
// (unknown flag, bad value, missing argument, UsageError).
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <new>
#include <string>

#include "commands.hpp"
#include "heap_tuning.hpp"
#include "rotclean/error.hpp"
#include "rotclean/version.hpp"

int main(int argc, char** argv) {
  rotclean::cli::tune_heap();
  CLI::App app{
      "rotclean cleans the rotation tracks of glTF 2.0 animations: exact normalization, sign\n"
      "continuity, resampling, and an object-space error report.",
      "rotclean"};
  app.set_version_flag("--version", std::string("rotclean ") + rotclean::kVersion,
                       "Print the version and exit");
  app.require_subcommand(0, 1);
  app.footer("Run 'rotclean COMMAND --help' for the flags of one command.");

  rotclean::cli::Handler handler;
  rotclean::cli::add_clean_command(app, handler);
  rotclean::cli::add_info_command(app, handler);
  rotclean::cli::add_diff_command(app, handler);
  rotclean::cli::add_batch_command(app, handler);
  rotclean::cli::add_sweep_command(app, handler);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive here too, as "errors" with exit code 0.
    app.exit(e);
    return e.get_exit_code() == 0 ? 0 : 2;
  }
  if (!handler) {
    std::cerr << app.help();
    return 2;
  }
  try {
    return handler();
  } catch (const rotclean::UsageError& e) {
    std::cerr << "rotclean: error: " << e.what() << "\n";
    return 2;
  } catch (const rotclean::InputError& e) {
    std::cerr << "rotclean: error: " << e.what() << "\n";
    return 1;
  } catch (const rotclean::OutputError& e) {
    std::cerr << "rotclean: error: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "rotclean: error: out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "rotclean: error: " << e.what() << "\n";
    return 1;
  }
}
