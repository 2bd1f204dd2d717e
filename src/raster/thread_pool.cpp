#include "thread_pool.hpp"

#include <emmintrin.h>

#include <chrono>

namespace gimbal::detail {

namespace {

// How long a thread polls before it sleeps on a condition variable.
constexpr auto kSpin = std::chrono::microseconds(2000);

// Polls `ready` with pause instructions for up to kSpin; true once it holds.
template <class Ready>
bool SpinFor(Ready ready) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (ready()) return true;
      _mm_pause();
    }
    if (std::chrono::steady_clock::now() >= until) return ready();
  }
}

}  // namespace

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::Drain(int worker) {
  for (;;) {
    const int task = next_.fetch_add(1, std::memory_order_relaxed);
    if (task >= tasks_) return;
    job_(fn_, task, worker);
  }
}

void ThreadPool::RunErased(int tasks, Job job, void* fn) {
  if (tasks <= 0) return;
  if (workers_.empty() || tasks == 1) {
    for (int t = 0; t < tasks; ++t) job(fn, t, 0);
    return;
  }
  {
    // Published under the mutex so that a worker about to sleep cannot miss it; the release
    // increment hands the job to the spinning ones.
    std::lock_guard lock(mutex_);
    job_ = job;
    fn_ = fn;
    tasks_ = tasks;
    next_.store(0, std::memory_order_relaxed);
    busy_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  Drain(0);
  auto finished = [this] { return busy_.load(std::memory_order_acquire) == 0; };
  if (!SpinFor(finished)) {
    std::unique_lock lock(mutex_);
    done_.wait(lock, finished);
  }
}

void ThreadPool::WorkerLoop(int worker) {
  uint64_t seen = 0;
  for (;;) {
    auto posted = [&] { return generation_.load(std::memory_order_acquire) != seen; };
    if (!SpinFor(posted)) {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, posted);
    }
    seen = generation_.load(std::memory_order_acquire);
    {
      std::lock_guard lock(mutex_);
      if (stop_) return;
    }
    Drain(worker);
    if (busy_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      // Taking the mutex orders this after the caller's check in done_.wait.
      std::lock_guard lock(mutex_);
      done_.notify_one();
    }
  }
}

}  // namespace gimbal::detail
