// The table of subcommands: later commands (trace, csg, view) are added here.
#include "commands.hpp"

#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>

namespace gimbal::cli {
std::optional<double> ParseNumber(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double d = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return std::nullopt;
  return d;
}

const CLI::Validator& Finite() {
  static const CLI::Validator v(
      [](std::string& s) {
        const auto d = ParseNumber(s);
        if (!d || !std::isfinite(*d)) return "'" + s + "' is not a finite number";
        return std::string();
      },
      "FINITE");
  return v;
}

CLI::Validator OpenRange(double lo, double hi) {
  std::ostringstream text;
  text << "(" << lo << ", " << hi << ")";
  const std::string range = text.str();
  return CLI::Validator(
      [lo, hi, range](std::string& s) {
        const auto d = ParseNumber(s);
        if (!d || !(*d > lo && *d < hi)) return "'" + s + "' is not in " + range;
        return std::string();
      },
      "in " + range);
}

const CLI::Validator& Positive() {
  static const CLI::Validator v(
      [](std::string& s) {
        const auto d = ParseNumber(s);
        if (!d || !std::isfinite(*d) || !(*d > 0.0)) return "'" + s + "' is not a number above 0";
        return std::string();
      },
      "> 0");
  return v;
}

const CLI::Validator& NonNegative() {
  static const CLI::Validator v(
      [](std::string& s) {
        const auto d = ParseNumber(s);
        if (!d || !std::isfinite(*d) || !(*d >= 0.0)) return "'" + s + "' is not a number >= 0";
        return std::string();
      },
      ">= 0");
  return v;
}

CLI::Validator IntegerIn(long lo, long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& s) {
        char* end = nullptr;
        const long v = s.empty() ? 0 : std::strtol(s.c_str(), &end, 10);
        if (s.empty() || end != s.c_str() + s.size() || v < lo || v > hi)
          return "'" + s + "' is not a whole number in " + range;
        return std::string();
      },
      "in " + range);
}

CLI::Validator Choice(std::vector<std::string> names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : "|") + n;
  return CLI::Validator(
      [names, list](std::string& s) {
        for (size_t i = 0; i < names.size(); ++i) {
          if (s == names[i]) {
            s = std::to_string(i);
            return std::string();
          }
        }
        return "'" + s + "' is not one of " + list;
      },
      list);
}

CLI::Option* AddSizeOption(CLI::App& app, const std::string& name, std::vector<int>& size, int max,
                           const std::string& help) {
  return app.add_option(name, size, help + " WxH")
      ->delimiter('x')
      ->expected(2)
      ->check(IntegerIn(1, max))
      ->default_str(std::to_string(size.at(0)) + "x" + std::to_string(size.at(1)));
}

CLI::Option* AddTripleOption(CLI::App& app, const std::string& name, std::vector<float>& v,
                             const std::string& help) {
  CLI::Option* o = app.add_option(name, v, help)->delimiter(',')->expected(3)->check(Finite());
  if (v.size() == 3) {
    std::ostringstream text;
    text << v[0] << "," << v[1] << "," << v[2];
    o->default_str(text.str());
  }
  return o;
}

bool IsBadValue(const CLI::ParseError& e) {
  return dynamic_cast<const CLI::ValidationError*>(&e) != nullptr ||
         dynamic_cast<const CLI::ConversionError*>(&e) != nullptr ||
         dynamic_cast<const CLI::ArgumentMismatch*>(&e) != nullptr;
}

std::span<const Command> Commands() {
  static const Command kCommands[] = {
      {"info", "Describe a scene: counts, bounds, load time", SetupInfo},
      {"pipeline", "Print the transformation pipeline for a built-in cube", SetupPipeline},
      {"render", "Rasterize a scene to a PNG: flat, Gouraud or Phong shading", SetupRender},
      {"trace",
       "Ray-trace a scene to a PNG or PFM: shadows, reflections, refraction, depth and other "
       "outputs",
       SetupTrace},
      {"collide",
       "Sweep spheres through a Quake III level or a mesh, or slide them along its walls",
       SetupCollide},
      {"bsp", "Build a scene's polygon BSP tree into a .gbsp file, or print a file's statistics",
       SetupBsp},
      {"csg", "Union, difference or intersection of two closed solids, written as OBJ or PLY",
       SetupCsg},
      {"view", "Fly and walk through a scene in a window, drawn by the rasterizer", SetupView},
  };
  return kCommands;
}

}  // namespace gimbal::cli
