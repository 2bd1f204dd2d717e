// `gimbal bsp build SCENE -o FILE.gbsp [--stats FILE.json]` builds the polygon BSP tree of a
// scene's world-space triangles and saves it; `gimbal bsp stats FILE.gbsp [--json]` reads one
// back (validating it) and prints its statistics.
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gimbal/bsp/bsp_file.hpp"
#include "gimbal/io/load_scene.hpp"

namespace gimbal::cli {
// Named after the file: the command line builds as one unity source.
namespace bsp_command {
namespace {

struct Options {
  std::string scene, out, stats, file;
  bool json = false;
  BspOptions build;
};

nlohmann::json StatsJson(const BspTree& tree) {
  const BspStats& s = tree.Stats();
  return {{"nodes", s.nodes},
          {"empty_leaves", s.emptyLeaves},
          {"solid_leaves", s.solidLeaves},
          {"max_depth", s.maxDepth},
          {"polygons_in", s.polygonsIn},
          {"degenerate", s.degenerate},
          {"polygons_out", s.polygonsOut},
          {"splits", s.splits},
          {"closed", s.closed},
          {"epsilon", tree.Epsilon()},
          {"build_ms", s.buildMs}};
}

void PrintStats(const BspTree& tree) {
  const BspStats& s = tree.Stats();
  std::printf("nodes        %zu (depth %zu)\n", s.nodes, s.maxDepth);
  std::printf("leaves       %zu empty, %zu solid\n", s.emptyLeaves, s.solidLeaves);
  std::printf("polygons     %zu in (%zu degenerate dropped), %zu out, %zu splits (+%.1f%%)\n",
              s.polygonsIn, s.degenerate, s.polygonsOut, s.splits,
              s.polygonsIn ? 100.0 * double(s.splits) / double(s.polygonsIn) : 0.0);
  std::printf("closed       %s\n", s.closed ? "yes (solid leaves are its inside)" : "no");
  std::printf("epsilon      %g\n", double(tree.Epsilon()));
  std::printf("build        %.1f ms\n", s.buildMs);
}

int Build(const Options& o) {
  SceneLoadOptions load;
  load.quake3.loadTextures = false;
  const Scene scene = LoadScene(o.scene, load);
  const BspTree tree = BspTree::Build(scene, o.build);
  SaveBsp(tree, o.out);
  PrintStats(tree);
  if (!o.stats.empty()) {
    std::ofstream file(o.stats);
    file << StatsJson(tree).dump(2) << "\n";
    if (!file) throw Failure(o.stats + ": cannot write the statistics");
  }
  return 0;
}

int Stats(const Options& o) {
  const BspTree tree = LoadBsp(o.file);
  if (o.json) {
    std::printf("%s\n", StatsJson(tree).dump(2).c_str());
  } else {
    PrintStats(tree);
  }
  return 0;
}

}  // namespace
}  // namespace bsp_command

Action SetupBsp(CLI::App& app) {
  using namespace bsp_command;
  auto o = std::make_shared<Options>();
  app.require_subcommand(1);
  CLI::App* build =
      app.add_subcommand("build", "Build a scene's polygon BSP tree into a .gbsp file");
  build
      ->add_option("scene", o->scene,
                   "builtin:NAME, scene.json, a mesh file, level.bsp or pak.pk3:maps/level.bsp")
      ->required();
  build->add_option("-o,--out", o->out, "The .gbsp file to write")->required();
  build->add_option("--stats", o->stats, "Write the statistics as JSON to this file");
  build->add_option("--candidates", o->build.candidates, "Splitting planes tried at each node")
      ->check(IntegerIn(1, 1024));
  build->add_option("--sample", o->build.sample, "Polygons each candidate is scored against")
      ->check(IntegerIn(1, 1 << 20));
  build->add_option("--split-weight", o->build.splitWeight, "Cost of a split against imbalance")
      ->check(NonNegative());
  CLI::App* stats = app.add_subcommand("stats", "Read a .gbsp file and print its statistics");
  stats->add_option("file", o->file, "A .gbsp file")->required();
  stats->add_flag("--json", o->json, "Print JSON");
  return [o, build, stats]() {
    if (build->parsed()) return Build(*o);
    if (stats->parsed()) return Stats(*o);
    return 2;
  };
}

}  // namespace gimbal::cli
