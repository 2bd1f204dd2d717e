#include "gimbal/core/thread_pool.hpp"

#include "spread.hpp"

#include <emmintrin.h>
#include <sched.h>

#include <algorithm>
#include <chrono>

namespace gimbal {

namespace {

using Clock = std::chrono::steady_clock;

// How long an idle thread polls before it sleeps. The stages of a frame follow each other
// within microseconds, and waking a sleeping thread can take far longer on a virtual machine, so
// idle threads poll; but they poll with sched_yield, which hands the core to any other thread
// that is ready to run on it. A thread that polled with pause instructions instead would take
// the core from the very thread it waits for when the two share one core, as they do when
// another program keeps a core busy.
constexpr auto kPoll = std::chrono::microseconds(2000);

// Polls `ready`, a few times at once, then yielding for up to kPoll; true once it holds.
template <class Ready>
bool PollFor(Ready ready) {
  for (int i = 0; i < 32; ++i) {
    if (ready()) return true;
    _mm_pause();
  }
  const auto until = Clock::now() + kPoll;
  for (;;) {
    if (ready()) return true;
    sched_yield();
    if (Clock::now() >= until) return ready();
  }
}

// The tasks this thread is running, innermost first (a task of one pool may run another's).
struct CurrentTask;
thread_local const CurrentTask* tCurrent = nullptr;

struct CurrentTask {
  CurrentTask(const ThreadPool* p, int w) : pool(p), worker(w), outer(tCurrent) { tCurrent = this; }
  ~CurrentTask() { tCurrent = outer; }
  CurrentTask(const CurrentTask&) = delete;
  CurrentTask& operator=(const CurrentTask&) = delete;
  const ThreadPool* pool;
  int worker;
  const CurrentTask* outer;
};

// The task of `pool` this thread is inside, if any.
const CurrentTask* Enclosing(const ThreadPool* pool) {
  for (const CurrentTask* t = tCurrent; t != nullptr; t = t->outer)
    if (t->pool == pool) return t;
  return nullptr;
}

}  // namespace

cpu_set_t detail::FreeCpus(const cpu_set_t& allowed, int mine, std::span<const int> others) {
  cpu_set_t free;
  CPU_ZERO(&free);
  if (!SharesCpu(mine, others)) return free;
  free = allowed;
  if (mine < CPU_SETSIZE) CPU_CLR(mine, &free);
  for (const int c : others)
    if (c >= 0 && c < CPU_SETSIZE) CPU_CLR(c, &free);
  return free;
}

int detail::MoveWithin(const cpu_set_t& target, const cpu_set_t& allowed) {
  if (sched_setaffinity(0, sizeof(target), &target) != 0) return -1;
  const int cpu = sched_getcpu();
  sched_setaffinity(0, sizeof(allowed), &allowed);
  return cpu;
}

int AvailableCores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

ThreadPool::ThreadPool(int threads) : size_(threads > 0 ? threads : AvailableCores()) {
  threads = size_;
  cpus_ = std::make_unique<std::atomic<int>[]>(static_cast<size_t>(threads));
  for (int i = 0; i < threads; ++i) cpus_[size_t(i)].store(-1, std::memory_order_relaxed);
  workers_.reserve(static_cast<size_t>(threads - 1));
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(sleepMutex_);
    stop_.store(true, std::memory_order_seq_cst);
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::Execute(Job job, void* fn, int task, int worker) {
  if (!failed_.load(std::memory_order_relaxed)) {
    try {
      CurrentTask current(this, worker);
      job(fn, task, worker);
    } catch (...) {
      std::lock_guard lock(errorMutex_);
      if (!error_) error_ = std::current_exception();
      failed_.store(true, std::memory_order_relaxed);
    }
  }
}

bool ThreadPool::Drain(int worker) {
  bool ran = false;
  uint64_t s = state_.load(std::memory_order_acquire);
  for (;;) {
    const auto next = static_cast<uint32_t>(s);
    if (next == kClosed) return ran;
    // Read after the state: if these belong to a newer stage than `s`, the stage was closed
    // before they were written, and the exchange below fails.
    const int tasks = tasks_.load(std::memory_order_acquire);
    if (next >= static_cast<uint32_t>(tasks)) return ran;
    const Job job = job_.load(std::memory_order_acquire);
    void* const fn = fn_.load(std::memory_order_acquire);
    if (!state_.compare_exchange_weak(s, s + 1, std::memory_order_acq_rel,
                                      std::memory_order_acquire))
      continue;
    Execute(job, fn, static_cast<int>(next), worker);
    ran = true;
    // Sequentially consistent with the caller's going to sleep: one of the two sees the other.
    if (done_.fetch_add(1, std::memory_order_seq_cst) + 1 == tasks &&
        callerAsleep_.load(std::memory_order_seq_cst)) {
      std::lock_guard lock(sleepMutex_);
      finished_.notify_one();
    }
    s = state_.load(std::memory_order_acquire);
  }
}

void ThreadPool::RunErased(int tasks, Job job, void* fn) {
  if (tasks <= 0) return;
  auto inlineOn = [&](int worker) {
    for (int t = 0; t < tasks; ++t) {
      CurrentTask current(this, worker);
      job(fn, t, worker);
    }
  };
  // Nested in one of this pool's tasks, whose workers are busy with the outer stage: inline, on
  // the enclosing task's worker.
  if (const CurrentTask* enclosing = Enclosing(this)) return inlineOn(enclosing->worker);
  std::lock_guard run(runMutex_);
  // Inside a task of another pool: inline too, on this thread as worker 0. Were this pool's
  // workers to take the tasks, one that ran back into the enclosing pool would wait for that
  // pool's stage, which waits for this one.
  if (workers_.empty() || tasks == 1 || tCurrent != nullptr) return inlineOn(0);
  cpus_[0].store(sched_getcpu(), std::memory_order_relaxed);
  const uint64_t gen = uint64_t(++generation_) << 32;
  state_.store(gen | kClosed, std::memory_order_seq_cst);
  job_.store(job, std::memory_order_release);
  fn_.store(fn, std::memory_order_release);
  tasks_.store(tasks, std::memory_order_release);
  done_.store(0, std::memory_order_relaxed);
  failed_.store(false, std::memory_order_relaxed);
  state_.store(gen, std::memory_order_seq_cst);  // open: task 0 is next
  if (sleepers_.load(std::memory_order_seq_cst) > 0) {
    std::lock_guard lock(sleepMutex_);
    wake_.notify_all();
  }
  Drain(0);
  auto finished = [&] { return done_.load(std::memory_order_seq_cst) == tasks; };
  if (!PollFor(finished)) {
    std::unique_lock lock(sleepMutex_);
    callerAsleep_.store(true, std::memory_order_seq_cst);
    finished_.wait(lock, finished);
    callerAsleep_.store(false, std::memory_order_relaxed);
  }
  state_.store(gen | kClosed, std::memory_order_release);
  if (failed_.load(std::memory_order_relaxed)) {
    std::exception_ptr e;
    {
      std::lock_guard lock(errorMutex_);
      std::swap(e, error_);
    }
    std::rethrow_exception(e);
  }
}

// How often a worker may move (MoveOffSharedCpu): it costs two system calls and a migration.
constexpr auto kMoveInterval = std::chrono::milliseconds(20);
thread_local Clock::time_point tNextMove;

void ThreadPool::MoveOffSharedCpu(int worker) {
  const int mine = sched_getcpu();
  cpus_[size_t(worker)].store(mine, std::memory_order_relaxed);
  int others[kMaxKnownCpus];
  const int n = std::min(Size(), kMaxKnownCpus);
  for (int k = 0; k < n; ++k)
    others[k] = k == worker ? -1 : cpus_[size_t(k)].load(std::memory_order_relaxed);
  const std::span<const int> known(others, size_t(n));
  if (!detail::SharesCpu(mine, known)) return;  // the common case: no clock, no system call
  const auto now = Clock::now();
  if (now < tNextMove) return;
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof(allowed), &allowed) != 0) return;
  cpu_set_t target = detail::FreeCpus(allowed, mine, known);
  if (CPU_COUNT(&target) == 0) return;
  tNextMove = now + kMoveInterval;
  const int moved = detail::MoveWithin(target, allowed);
  if (moved >= 0) cpus_[size_t(worker)].store(moved, std::memory_order_relaxed);
}

void ThreadPool::WorkerLoop(int worker) {
  for (;;) {
    MoveOffSharedCpu(worker);
    Drain(worker);
    // Wait for a stage with a task left to claim.
    auto posted = [&] {
      if (stop_.load(std::memory_order_seq_cst)) return true;
      const uint64_t s = state_.load(std::memory_order_seq_cst);
      const auto next = static_cast<uint32_t>(s);
      return next != kClosed &&
             next < static_cast<uint32_t>(tasks_.load(std::memory_order_acquire));
    };
    if (!PollFor(posted)) {
      std::unique_lock lock(sleepMutex_);
      sleepers_.fetch_add(1, std::memory_order_seq_cst);
      wake_.wait(lock, posted);
      sleepers_.fetch_sub(1, std::memory_order_relaxed);
    }
    if (stop_.load(std::memory_order_acquire)) return;
  }
}

}  // namespace gimbal
