#include "bench_util.hpp"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <map>

#include "gimbal/scene/primitives.hpp"

namespace gimbal::bench {
namespace {

bool gSmoke = false;

// Console output as usual, and the median real time of each benchmark kept for the ratios.
class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      // The benchmark's own name, without what the run adds to it (e.g. "/real_time").
      const std::string name = r.run_name.function_name;
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "median") continue;
      // With repetitions the median aggregate wins; without, the single iteration run.
      if (r.run_type == Run::RT_Aggregate || !medians.count(name))
        medians[name] = r.GetAdjustedRealTime();
    }
  }
  std::map<std::string, double> medians;
};

}  // namespace

bool Smoke() { return gSmoke; }

Scene TextExperimentScene() {
  Scene s;
  s.meshes.push_back(Teapot(1.0f, 14));
  s.meshes.push_back(Torus(0.8f, 0.25f, 48, 24));
  s.meshes.push_back(Plane(8.0f, 8.0f));
  s.instances.push_back({0, matrix4::Identity});
  s.instances.push_back({1, matrix4::Translation({1.8f, 0.3f, 0.6f})});
  s.instances.push_back({2, matrix4::Translation({0.0f, -0.05f, 0.0f})});
  return s;
}

int RunAndReport(int argc, char** argv, const std::function<bool()>& validate,
                 const std::vector<Ratio>& ratios) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--smoke") == 0) {
      gSmoke = true;
      continue;
    }
    args.push_back(argv[i]);
  }
  // The machine's speed drifts over tens of seconds: the repetitions of all benchmarks run in a
  // random interleaved order, so that both sides of a ratio sample the same spells.
  static char reps[] = "--benchmark_repetitions=9";
  static char interleave[] = "--benchmark_enable_random_interleaving=true";
  static char aggregates[] = "--benchmark_report_aggregates_only=true";
  static char smokeTime[] = "--benchmark_min_time=0.001";
  if (gSmoke) {
    args.push_back(smokeTime);
  } else {
    args.insert(args.begin() + 1, aggregates);
    args.insert(args.begin() + 1, interleave);
    args.insert(args.begin() + 1, reps);
  }
  if (!validate()) {
    std::fprintf(stderr, "benchmark: validation failed: gimbal and its peer disagree\n");
    return 1;
  }
  std::printf("validation: gimbal and its peer agree\n");
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 2;
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  std::printf("\nRatios (median real time; below 1 means gimbal is faster)%s\n",
              gSmoke ? " [smoke run: sizes reduced, figures meaningless]" : "");
  for (const Ratio& r : ratios) {
    const auto a = reporter.medians.find(r.numerator), b = reporter.medians.find(r.denominator);
    if (a == reporter.medians.end() || b == reporter.medians.end()) continue;
    const double ratio = a->second / b->second;
    // Three decimals, or three significant digits (and the inverse) for ratios far below 1.
    if (ratio >= 0.01) {
      std::printf("  %-60s %7.3f", r.label.c_str(), ratio);
    } else {
      std::printf("  %-60s %7.3g (1/%.0f)", r.label.c_str(), ratio, 1.0 / ratio);
    }
    if (r.target > 0.0)
      std::printf("   (target <= %g: %s)", r.target, ratio <= r.target ? "met" : "NOT met");
    std::printf("\n");
  }
  return 0;
}

}  // namespace gimbal::bench
