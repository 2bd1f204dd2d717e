// The gimbal command line's subcommands, registered in one table (commands.cpp).
#pragma once

#include <functional>
#include <span>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace gimbal::cli {

// A runtime failure: main prints "gimbal: error: <what>" and exits with 1.
struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Runs a parsed subcommand; returns the process exit code.
using Action = std::function<int()>;

struct Command {
  const char* name;
  const char* summary;
  // Declares the subcommand's options on `app` and returns what to run once they are parsed.
  Action (*setup)(CLI::App& app);
};

std::span<const Command> Commands();

// One per subcommand, defined in <name>_command.cpp.
Action SetupInfo(CLI::App& app);
Action SetupPipeline(CLI::App& app);
Action SetupRender(CLI::App& app);

}  // namespace gimbal::cli
