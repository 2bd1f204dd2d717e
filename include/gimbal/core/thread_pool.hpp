// gimbal's scheduler: a pool of threads that runs a stage's tasks, many more of them than there
// are threads, each taken from a shared counter by whichever thread is free. The renderers and
// the tree builds run on it.
//
// Built for threads that share their cores with other programs: nothing waits for a given
// thread. A stage ends when its last task is done; a worker that has not woken up by then
// simply finds nothing left. Tasks are claimed one at a time, so a preempted thread holds up at
// most the one task it is running. Idle threads poll for the next stage with sched_yield, which
// gives their core to any thread ready to run on it, and sleep after 2 ms: they never keep a
// core from the thread that is doing the work.
//
// When another program keeps a core busy, the kernel often leaves two of the pool's threads
// sharing one CPU while the other program has a CPU to itself, and the second thread then adds
// nothing. So a worker that starts a stage on the same CPU as another of the pool's threads,
// while an allowed CPU has none of them, moves there (narrowing its affinity mask for a moment,
// then restoring it; at most every 20 ms).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace gimbal {

// The threads this process may run on: the CPUs in its affinity mask (at least 1).
int AvailableCores();

class ThreadPool {
 public:
  // `threads` counts the calling thread (1 runs every task inline on it); 0 or less means
  // AvailableCores().
  explicit ThreadPool(int threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // The threads that run tasks, the caller's included: worker indices are [0, Size()).
  int Size() const { return size_; }

  // Calls fn(task, worker) once for every task in [0, tasks) and returns when all are done.
  // Which worker runs which task varies from call to call: callers write results by task, and
  // use the worker index only for scratch space. If tasks throw, the remaining ones are skipped
  // and the first exception is rethrown here. A Run from inside one of this pool's tasks runs
  // its tasks inline, on that worker; from inside another pool's task, inline on the calling
  // thread as worker 0, in its turn; calls from different outside threads take turns. No
  // allocation: the callable is passed by reference.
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
  // Claims and runs tasks of the current stage until none is left; true if it ran any.
  bool Drain(int worker);
  void Execute(Job job, void* fn, int task, int worker);
  // Records the CPU worker `worker` (the calling thread, never the caller of Run) is on, and
  // when another of the pool's threads is on it too, moves to an allowed CPU none of them is on.
  void MoveOffSharedCpu(int worker);

  static constexpr uint32_t kClosed = 0xFFFFFFFFu;  // state_'s low half between stages

  int size_;  // set before the workers start: they read it while the others are made
  std::vector<std::thread> workers_;
  // The stage: generation << 32 | the next task to claim (kClosed while a stage is set up). A
  // claim is a compare-exchange on the whole word, so a thread that read an older stage's
  // fields cannot claim a task of a newer one.
  std::atomic<uint64_t> state_{kClosed};
  std::atomic<Job> job_{nullptr};
  std::atomic<void*> fn_{nullptr};
  std::atomic<int> tasks_{0};
  std::atomic<int> done_{0};         // tasks finished (or skipped) in the current stage
  std::atomic<bool> failed_{false};  // a task threw: skip the rest
  std::exception_ptr error_;         // the first exception, under errorMutex_
  std::mutex errorMutex_;
  uint32_t generation_ = 0;  // the caller's, under runMutex_
  std::mutex runMutex_;      // one outside caller at a time

  // Sleeping: workers wait on wake_ for a new stage, the caller on done_ for the last task.
  std::mutex sleepMutex_;
  std::condition_variable wake_, finished_;
  std::atomic<int> sleepers_{0};
  std::atomic<bool> callerAsleep_{false};
  std::atomic<bool> stop_{false};

  // The CPU each thread last started a stage on (-1: not known); the first kMaxKnownCpus
  // threads' are compared.
  static constexpr int kMaxKnownCpus = 64;
  std::unique_ptr<std::atomic<int>[]> cpus_;
};

}  // namespace gimbal
