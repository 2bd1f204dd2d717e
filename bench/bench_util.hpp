// Shared benchmark driver: runs the registered benchmarks (median of repetitions), then prints
// each gimbal / peer ratio. Pairs are named "<case>/gimbal" and "<case>/<peer>".
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace gimbal::bench {

struct Ratio {
  std::string label;      // e.g. "4x4 multiply: gimbal / glm"
  std::string numerator;  // benchmark names
  std::string denominator;
  double target = 0.0;  // ratio the issue asks for (<= target), 0 for information only
};

// Parses --smoke (small inputs and one short run, for the test suite) and Google Benchmark's
// flags, checks `validate` (gimbal and the peer agree on the work), runs everything and prints
// the ratios. Returns the process exit code: 1 when validation fails.
int RunAndReport(int argc, char** argv, const std::function<bool()>& validate,
                 const std::vector<Ratio>& ratios);

// True when the benchmark runs as a quick smoke test (smaller inputs).
bool Smoke();

}  // namespace gimbal::bench
