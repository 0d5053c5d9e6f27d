#pragma once
// Every subcommand on one CLI11 root, and a way to run a whole hopnav command line in this
// process (hopnav demo runs its stages as the very commands a user would type).
#include <string>
#include <vector>

#include "cli.hpp"

namespace hopnav::app {

/// Adds every subcommand (and --version) to `root`.
std::vector<Command> add_commands(CLI::App& root);

/// Parses and runs `args` (without the program name) on a fresh root. Failures propagate as
/// exceptions (InputError for bad input); a parse error is an InternalError (the caller built it).
void run_stage(const std::vector<std::string>& args);

}  // namespace hopnav::app
