#include "commands.hpp"

#include <algorithm>

#include "hopnav/core/error.hpp"
#include "hopnav/core/limits.hpp"
#include "hopnav/core/version.hpp"

namespace hopnav::app {

std::vector<Command> add_commands(CLI::App& root) {
  root.set_version_flag("--version", std::string("hopnav ") + hopnav::kVersion);
  root.add_option_function<std::string>(
          "--max-input-memory", [](const std::string& text) { core::set_input_memory_limit(core::parse_byte_size(text, "--max-input-memory")); },
          "Refuse input files that would need more memory than this to read, e.g. 512M or 16G (default: $HOPNAV_MAX_INPUT_MEMORY, else 8G)")
      ->check(CLI::Validator(
          [](std::string& text) {
            try {
              core::parse_byte_size(text, "--max-input-memory");
              return std::string();
            } catch (const InputError& e) {
              return e.problem();
            }
          },
          "SIZE"));
  root.require_subcommand(1);
  root.fallthrough(false);
  return {add_info(root),     add_convert(root), add_generate(root), add_gravity(root), add_propagate(root),
          add_simulate(root), add_preprocess(root), add_sample(root), add_train(root),   add_evaluate(root),
          add_export(root),   add_render(root),  add_demo(root)};
}

void run_stage(const std::vector<std::string>& args) {
  CLI::App root{"hopnav", "hopnav"};
  const std::vector<Command> commands = add_commands(root);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    root.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw InternalError("stage 'hopnav " + (args.empty() ? std::string() : args.front()) + "': " + e.what());
  }
  for (const Command& command : commands) {
    if (command.app->parsed()) command.run();
  }
}

}  // namespace hopnav::app
