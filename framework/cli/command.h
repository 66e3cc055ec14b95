// How a `ccgs` subcommand plugs into the tool: each command_<name>.cc registers itself with
// CCGS_REGISTER_COMMAND, declaring its options on a CLI11 subcommand and returning the action
// to run. The action returns the exit code (0 success, 1 runtime failure); usage errors (2) and
// exceptions are mapped in main.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace ccgs::cli {

// Options every command shares.
struct GlobalOptions {
  std::vector<std::string> plugin_dirs;  // --plugin-dir, searched after the install's and CCGS_PLUGIN_PATH
  bool quiet = false;                    // --quiet: no progress, no info lines
};

using CommandAction = std::function<int()>;
// Declares options on `command` (already created, named and described) and returns the action.
using CommandSetup = std::function<CommandAction(CLI::App& command, const GlobalOptions& global)>;

struct CommandRegistration {
  std::string name;  // "info", or "eval masks" for a subcommand of a command group
  std::string description;
  CommandSetup setup;
};

std::vector<CommandRegistration>& CommandRegistry();

struct CommandRegistrar {
  CommandRegistrar(std::string name, std::string description, CommandSetup setup) {
    CommandRegistry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

}  // namespace ccgs::cli

// CCGS_REGISTER_COMMAND(eval_masks, "eval masks", "Scores predicted masks against ground truth", Setup);
// A name with a space makes the first word a command group (created on first use).
#define CCGS_REGISTER_COMMAND(identifier, name, description, setup) \
  static ::ccgs::cli::CommandRegistrar ccgs_command_registrar_##identifier(name, description, setup)
