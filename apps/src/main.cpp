// hopnav: one command line over the hopnav libraries. Parses arguments, runs the chosen
// subcommand, turns exceptions into one-line messages and exit codes.
#include <cstdio>
#include <exception>
#include <new>
#include <vector>

#include "cli.hpp"
#include "commands.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/raycast/scene.hpp"

namespace {

int fail(int code, const std::string& message) {
  std::string line = message;
  for (char& c : line) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  std::fprintf(stderr, "hopnav: error: %s\n", line.c_str());
  return code;
}

/// With HOPNAV_DEBUG_SCENE_BUILDS=1: one line per mesh a scene (BVH) was built of, and how many
/// times, so that tests can check that no command builds the same BVH twice.
void report_scene_builds() {
  for (const auto& [digest, count] : hopnav::raycast::Scene::builds_by_mesh()) {
    std::fprintf(stderr, "hopnav: debug: scene builds %s %d\n", digest.c_str(), count);
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace hopnav::app;
  CLI::App root{"hopnav: plans how a hopping rover gets around on an asteroid or comet", "hopnav"};
  std::vector<Command> commands = add_commands(root);
  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return root.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(kBadInput, std::string(e.what()) + " (see hopnav --help)");
  }
  try {
    for (const Command& command : commands) {
      if (command.app->parsed()) command.run();
    }
    report_scene_builds();
  } catch (const hopnav::InputError& e) {
    return fail(kBadInput, e.what());
  } catch (const hopnav::Error& e) {
    return fail(kInternal, e.what());
  } catch (const std::bad_alloc&) {
    return fail(kInternal, "out of memory");
  } catch (const std::exception& e) {
    return fail(kInternal, std::string("internal error: ") + e.what());
  }
  return kOk;
}
