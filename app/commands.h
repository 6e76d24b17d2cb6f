// Subcommand registry of the forcecap command: each app/<name>.cc registers one subcommand.
#pragma once

#include <string>
#include <vector>

namespace forcecap::app {

// A subcommand gets its arguments (after the subcommand's name) and returns the exit code.
using CommandFn = int (*)(const std::vector<std::string>& args);

struct Command {
  const char* name;
  const char* summary;
  CommandFn run;
};

bool register_command(const Command& command);
const std::vector<Command>& commands();

// Usage error: prints "forcecap <command>: <message>" to stderr and returns exit code 2.
int usage_error(const std::string& command, const std::string& message);

}  // namespace forcecap::app
