// Shared benchmark driver: runs the registered benchmarks (median of repetitions), then prints
// each gimbal / peer ratio. Pairs are named "<case>/gimbal" and "<case>/<peer>".
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "gimbal/scene/scene.hpp"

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

// The scene of the text's experiment (bench/bsp and bench/trace): a teapot (tessellation 14), a
// torus and a floor, 14,738 triangles in three instances.
Scene TextExperimentScene();

// A thread that keeps one core busy while it lives, as another program would: the "loaded"
// cases run their work beside one.
class BusyCore {
 public:
  BusyCore()
      : thread_([this] {
          while (!stop_.load(std::memory_order_relaxed)) {
          }
        }) {}
  ~BusyCore() {
    stop_.store(true);
    thread_.join();
  }
  BusyCore(const BusyCore&) = delete;
  BusyCore& operator=(const BusyCore&) = delete;

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace gimbal::bench
