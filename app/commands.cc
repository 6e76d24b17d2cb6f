// The subcommand registry (app/commands.h).
#include "app/commands.h"

#include <cstdio>
#include <string>
#include <vector>

namespace forcecap::app {

namespace {
std::vector<Command>& registry() {
  static std::vector<Command> all;
  return all;
}
}  // namespace

bool register_command(const Command& command) {
  registry().push_back(command);
  return true;
}

const std::vector<Command>& commands() { return registry(); }

int usage_error(const std::string& command, const std::string& message) {
  std::fprintf(stderr, "forcecap %s: %s\n", command.c_str(), message.c_str());
  return 2;
}

}  // namespace forcecap::app
