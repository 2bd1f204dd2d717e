// gimbal: the command line. Usage errors exit 2 with the usage; bad values (refused by the
// options' validators or by the command) and runtime errors exit 1 with one
// "gimbal: error: ..." line on stderr.
#include <cstdio>
#include <exception>
#include <map>
#include <string>

#include "commands.hpp"
#include "gimbal/core/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"gimbal: the foundations of 3D graphics on the CPU", "gimbal"};
  app.set_version_flag("--version", std::string("gimbal ") + gimbal::Version());
  app.require_subcommand(1);

  std::map<const CLI::App*, gimbal::cli::Action> actions;
  for (const gimbal::cli::Command& c : gimbal::cli::Commands()) {
    CLI::App* sub = app.add_subcommand(c.name, c.summary);
    actions[sub] = c.setup(*sub);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (gimbal::cli::IsBadValue(e)) {
      std::fprintf(stderr, "gimbal: error: %s\n", e.what());
      return 1;
    }
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  try {
    for (const CLI::App* sub : app.get_subcommands()) return actions.at(sub)();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gimbal: error: %s\n", e.what());
    return 1;
  }
  return 2;
}
