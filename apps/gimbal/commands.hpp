// The gimbal command line's subcommands, registered in one table (commands.cpp).
#pragma once

#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace gimbal::cli {

// A runtime failure: main prints "gimbal: error: <what>" and exits with 1.
struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Options declared with CLI11's own validators and delimiters. Values they refuse are bad values
// (exit 1, one "gimbal: error:" line); unknown options, missing arguments and the like are
// usage errors (exit 2, with the usage).

// The whole of `s` as a number (strtod's syntax), or nothing.
std::optional<double> ParseNumber(const std::string& s);
// A number that is finite (CLI11's converters take "nan" and "inf").
const CLI::Validator& Finite();
// A number in the open interval (lo, hi); a finite number above 0 or at least 0.
CLI::Validator OpenRange(double lo, double hi);
const CLI::Validator& Positive();
const CLI::Validator& NonNegative();
// A whole number in [lo, hi].
CLI::Validator IntegerIn(long lo, long hi);
// One of `names`, turned into its index: for an enum whose values are 0, 1, ... in that order.
CLI::Validator Choice(std::vector<std::string> names);
// WxH, each side in [1, max]: `size` receives {W, H}.
CLI::Option* AddSizeOption(CLI::App& app, const std::string& name, std::vector<int>& size, int max,
                           const std::string& help);
// Three comma-separated finite numbers (X,Y,Z or R,G,B) into `v`.
CLI::Option* AddTripleOption(CLI::App& app, const std::string& name, std::vector<float>& v,
                             const std::string& help);
// Whether a CLI11 parse error is a refused value (exit 1) rather than a usage error (exit 2).
bool IsBadValue(const CLI::ParseError& e);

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
Action SetupBsp(CLI::App& app);
Action SetupCollide(CLI::App& app);
Action SetupCsg(CLI::App& app);
Action SetupInfo(CLI::App& app);
Action SetupPipeline(CLI::App& app);
Action SetupRender(CLI::App& app);
Action SetupTrace(CLI::App& app);
Action SetupView(CLI::App& app);

}  // namespace gimbal::cli
