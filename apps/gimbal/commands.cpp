// The table of subcommands: later commands (info, render, trace, bsp) are added here.
#include "commands.hpp"

namespace gimbal::cli {

std::span<const Command> Commands() {
  static const Command kCommands[] = {
      {"info", "Describe a scene: counts, bounds, load time", SetupInfo},
      {"pipeline", "Print the transformation pipeline for a built-in cube", SetupPipeline},
      {"render", "Rasterize a scene to a PNG: flat, Gouraud or Phong shading", SetupRender},
  };
  return kCommands;
}

}  // namespace gimbal::cli
