// A small fixed pool for the renderer's stages: Run(n, fn) calls fn(task, worker) for every task
// in [0, n) across the workers and the calling thread, and returns when all are done. Tasks are
// taken in increasing order from a shared counter; which worker runs which task varies, so
// callers write results by task, never by worker, wherever the output must be deterministic.
// A frame runs its stages back to back, and waking a sleeping thread can take milliseconds on a
// virtual machine: so idle workers and the waiting caller spin for a short while before they
// sleep.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace gimbal::detail {

class ThreadPool {
 public:
  // `threads` counts the calling thread: 1 runs everything inline.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int Size() const { return static_cast<int>(workers_.size()) + 1; }
  // fn(task, worker) must not throw. No allocation: the callable is passed by reference.
  template <class F>
  void Run(int tasks, F&& fn) {
    using T = std::remove_reference_t<F>;
    RunErased(
        tasks, [](void* f, int task, int worker) { (*static_cast<T*>(f))(task, worker); },
        const_cast<void*>(static_cast<const void*>(&fn)));
  }

 private:
  using Job = void (*)(void* fn, int task, int worker);
  void RunErased(int tasks, Job job, void* fn);
  void WorkerLoop(int worker);
  void Drain(int worker);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  Job job_ = nullptr;
  void* fn_ = nullptr;
  int tasks_ = 0;
  std::atomic<int> next_{0};
  std::atomic<int> busy_{0};
  std::atomic<uint64_t> generation_{0};
  bool stop_ = false;
};

}  // namespace gimbal::detail
