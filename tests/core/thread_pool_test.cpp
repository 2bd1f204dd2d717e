// The scheduler: every task once, worker indices exclusive, exceptions carried to the caller,
// nested and concurrent calls, a pool of one, more threads than cores, the affinity mask.
#include "gimbal/core/thread_pool.hpp"

#include "core/spread.hpp"

#include <gtest/gtest.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

namespace gimbal {
namespace {

// Runs `tasks` tasks and checks that each ran once, on a worker index in range that no other
// task held at the same time (the renderers keep per-worker scratch).
void ExpectEachTaskOnce(ThreadPool& pool, int tasks) {
  std::vector<std::atomic<int>> runs(static_cast<size_t>(tasks));
  std::vector<std::atomic<int>> busy(static_cast<size_t>(pool.Size()));
  std::atomic<int> badWorker{0}, overlap{0};
  pool.Run(tasks, [&](int task, int worker) {
    if (worker < 0 || worker >= pool.Size()) {
      badWorker.fetch_add(1);
      return;
    }
    if (busy[size_t(worker)].exchange(1) != 0) overlap.fetch_add(1);
    runs[size_t(task)].fetch_add(1);
    busy[size_t(worker)].store(0);
  });
  EXPECT_EQ(badWorker.load(), 0);
  EXPECT_EQ(overlap.load(), 0);
  int wrong = 0;
  for (auto& r : runs) wrong += r.load() != 1;
  EXPECT_EQ(wrong, 0) << "of " << tasks << " tasks on " << pool.Size() << " threads";
}

TEST(ThreadPool, RunsEveryTaskOnceForAnyPoolAndTaskCount) {
  // 16 threads on this machine's 2 cores: more threads than cores.
  for (int threads : {1, 2, 3, 16}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.Size(), threads);
    for (int tasks : {0, 1, 2, 3, 7, 64, 1000}) ExpectEachTaskOnce(pool, tasks);
  }
}

TEST(ThreadPool, BackToBackStagesNeverMixTheirTasks) {
  // Many short stages: a worker that wakes late must not claim a task of the stage after the
  // one it saw, nor run an old stage's function.
  ThreadPool pool(3);
  std::vector<int> out(64);
  for (int stage = 0; stage < 3000; ++stage) {
    const int tasks = 1 + stage % 37;
    pool.Run(tasks, [&](int task, int) { out[size_t(task)] = stage; });
    for (int t = 0; t < tasks; ++t) ASSERT_EQ(out[size_t(t)], stage) << "task " << t;
  }
}

TEST(ThreadPool, PoolOfOneRunsInlineInOrder) {
  ThreadPool pool(1);
  std::vector<int> order;
  const auto caller = std::this_thread::get_id();
  bool sameThread = true;
  pool.Run(5, [&](int task, int worker) {
    order.push_back(task);
    sameThread = sameThread && worker == 0 && std::this_thread::get_id() == caller;
  });
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_TRUE(sameThread);
}

TEST(ThreadPool, DefaultSizeIsTheAvailableCores) {
  const int cores = AvailableCores();
  EXPECT_GE(cores, 1);
  EXPECT_LE(cores, std::max(1, static_cast<int>(std::thread::hardware_concurrency())));
  ThreadPool pool;
  EXPECT_EQ(pool.Size(), cores);
  EXPECT_EQ(ThreadPool(0).Size(), cores);
}

TEST(ThreadPool, AvailableCoresFollowsTheAffinityMask) {
  cpu_set_t saved;
  ASSERT_EQ(sched_getaffinity(0, sizeof(saved), &saved), 0);
  int first = -1;
  for (int c = 0; c < CPU_SETSIZE && first < 0; ++c)
    if (CPU_ISSET(c, &saved)) first = c;
  ASSERT_GE(first, 0);
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(first, &one);
  ASSERT_EQ(sched_setaffinity(0, sizeof(one), &one), 0);
  const int restricted = AvailableCores();
  const int size = ThreadPool(0).Size();
  ASSERT_EQ(sched_setaffinity(0, sizeof(saved), &saved), 0);
  EXPECT_EQ(restricted, 1);
  EXPECT_EQ(size, 1);
  EXPECT_EQ(AvailableCores(), CPU_COUNT(&saved));
}

TEST(ThreadPool, ExceptionReachesTheCallerAndThePoolGoesOn) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    std::atomic<int> ran{0};
    try {
      pool.Run(200, [&](int task, int) {
        ran.fetch_add(1);
        if (task == 17) throw std::runtime_error("task 17");
      });
      ADD_FAILURE() << "no exception with " << threads << " threads";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "task 17");
    }
    EXPECT_GE(ran.load(), 1);
    EXPECT_LE(ran.load(), 200);
    // Only the first of several is rethrown.
    EXPECT_THROW(pool.Run(50, [](int, int) { throw std::logic_error("every task"); }),
                 std::logic_error);
    ExpectEachTaskOnce(pool, 100);  // and the pool is whole afterwards
  }
}

TEST(ThreadPool, NestedRunsCompleteOnTheEnclosingWorker) {
  ThreadPool pool(3), other(2);
  constexpr int kOuter = 12, kInner = 9;
  std::vector<std::atomic<int>> inner(kOuter * kInner);
  std::atomic<int> wrongWorker{0};
  pool.Run(kOuter, [&](int outer, int worker) {
    // Into the same pool: inline on this worker.
    pool.Run(kInner, [&](int task, int w) {
      if (w != worker) wrongWorker.fetch_add(1);
      inner[size_t(outer * kInner + task)].fetch_add(1);
    });
    // Into another pool, whose tasks run back into the first one: inline on this thread, so
    // that no thread outside the first pool's stage waits for it. (Taken by the other pool's
    // worker, a task would wait for the first pool's stage, which waits for it: the spin gives
    // that worker time to claim one.)
    other.Run(2, [&](int, int w2) {
      if (w2 != 0) wrongWorker.fetch_add(1);
      const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(200);
      while (std::chrono::steady_clock::now() < until) {
      }
      pool.Run(3, [&](int, int w) {
        if (w != worker) wrongWorker.fetch_add(1);
      });
    });
  });
  EXPECT_EQ(wrongWorker.load(), 0);
  int wrong = 0;
  for (auto& r : inner) wrong += r.load() != 1;
  EXPECT_EQ(wrong, 0);
}

TEST(ThreadPool, CallersFromSeveralThreadsTakeTurns) {
  ThreadPool pool(2);
  std::atomic<int> total{0}, failures{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 3; ++c) {
    callers.emplace_back([&] {
      for (int i = 0; i < 200; ++i) {
        std::vector<std::atomic<int>> busy(static_cast<size_t>(pool.Size()));
        pool.Run(8, [&](int, int worker) {
          if (busy[size_t(worker)].exchange(1) != 0) failures.fetch_add(1);
          total.fetch_add(1);
          busy[size_t(worker)].store(0);
        });
      }
    });
  }
  for (std::thread& t : callers) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(total.load(), 3 * 200 * 8);
}

TEST(ThreadPool, AStageDoesNotWaitForAWorkerThatNeverWakes) {
  // One task blocks its worker until every other task is done: the rest must not wait for that
  // worker (with fixed shares per thread, its share would never be taken).
  ThreadPool pool(3);
  constexpr int kTasks = 300;
  std::atomic<int> done{0};
  std::atomic<bool> release{false};
  pool.Run(kTasks, [&](int task, int) {
    if (task == 0) {
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
      while (done.load() < kTasks - 1 && std::chrono::steady_clock::now() < until)
        std::this_thread::yield();
      release = done.load() == kTasks - 1;
      return;
    }
    done.fetch_add(1);
  });
  EXPECT_TRUE(release.load()) << "the other threads stopped taking tasks";
}

TEST(ThreadPool, DestroysCleanlyWhileWorkersSleepOrPoll) {
  for (int i = 0; i < 50; ++i) {
    auto pool = std::make_unique<ThreadPool>(4);
    if (i % 2 == 0) ExpectEachTaskOnce(*pool, 10);
    if (i % 5 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    pool.reset();
  }
}

cpu_set_t Cpus(std::initializer_list<int> cpus) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int c : cpus) CPU_SET(c, &set);
  return set;
}

TEST(ThreadPoolSpread, FreeCpusAreTheAllowedOnesNoThreadIsOn) {
  const cpu_set_t four = Cpus({0, 1, 2, 3});
  // Sharing CPU 1 with the caller: any allowed CPU but 1.
  const std::vector<int> caller1 = {1, -1};
  cpu_set_t got = detail::FreeCpus(four, 1, caller1);
  cpu_set_t want = Cpus({0, 2, 3});
  EXPECT_TRUE(CPU_EQUAL(&got, &want));
  // Three threads on 1, 1 and 3: 0 and 2.
  const std::vector<int> three = {1, -1, 3};
  got = detail::FreeCpus(four, 1, three);
  want = Cpus({0, 2});
  EXPECT_TRUE(CPU_EQUAL(&got, &want));
  // Not shared: stay.
  const std::vector<int> apart = {0, -1};
  EXPECT_EQ(CPU_COUNT(&(got = detail::FreeCpus(four, 1, apart))), 0);
  // Every allowed CPU taken: stay.
  const std::vector<int> full = {0, 1};
  EXPECT_EQ(CPU_COUNT(&(got = detail::FreeCpus(Cpus({0, 1}), 0, full))), 0);
  // Only CPUs in the mask: 5 is free but not allowed.
  const std::vector<int> onTwo = {2};
  got = detail::FreeCpus(Cpus({2, 5}), 2, onTwo);
  EXPECT_EQ(CPU_COUNT(&got), 1);
  EXPECT_TRUE(CPU_ISSET(5, &got));
  got = detail::FreeCpus(Cpus({2}), 2, onTwo);
  EXPECT_EQ(CPU_COUNT(&got), 0);
  // Its own CPU not known: stay.
  const std::vector<int> unknown = {-1};
  EXPECT_EQ(CPU_COUNT(&(got = detail::FreeCpus(four, -1, unknown))), 0);
}

// A move lands on a CPU of the target and leaves the thread's affinity mask as it found it.
TEST(ThreadPoolSpread, AMoveKeepsTheAffinityMask) {
  cpu_set_t saved;
  ASSERT_EQ(sched_getaffinity(0, sizeof(saved), &saved), 0);
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &saved)) cpus.push_back(c);
  for (const int c : cpus) {
    const cpu_set_t target = Cpus({c});
    EXPECT_EQ(detail::MoveWithin(target, saved), c);
    cpu_set_t after;
    ASSERT_EQ(sched_getaffinity(0, sizeof(after), &after), 0);
    EXPECT_TRUE(CPU_EQUAL(&after, &saved)) << "the mask changed moving to CPU " << c;
  }
  // A target with no CPU this process may use: no move, the mask unchanged.
  cpu_set_t none;
  CPU_ZERO(&none);
  EXPECT_EQ(detail::MoveWithin(none, saved), -1);
  cpu_set_t after;
  ASSERT_EQ(sched_getaffinity(0, sizeof(after), &after), 0);
  EXPECT_TRUE(CPU_EQUAL(&after, &saved));
}

// Whatever the kernel and the moves do, stages started with the caller on one CPU still run
// every task once, and the workers' masks stay as they were.
TEST(ThreadPoolSpread, WorkersKeepTheirMasksWhileTheCallerIsPinned) {
  cpu_set_t saved;
  ASSERT_EQ(sched_getaffinity(0, sizeof(saved), &saved), 0);
  int first = -1;
  for (int c = 0; c < CPU_SETSIZE && first < 0; ++c)
    if (CPU_ISSET(c, &saved)) first = c;
  ThreadPool pool(3);  // made while the mask is wide: the workers keep it
  std::vector<std::atomic<long>> tids(3);
  const cpu_set_t one = Cpus({first});
  ASSERT_EQ(sched_setaffinity(0, sizeof(one), &one), 0);
  for (int i = 0; i < 200; ++i) {
    ExpectEachTaskOnce(pool, 24);
    pool.Run(8, [&](int, int w) { tids[size_t(w)].store(syscall(SYS_gettid)); });
  }
  ASSERT_EQ(sched_setaffinity(0, sizeof(saved), &saved), 0);
  for (size_t w = 1; w < tids.size(); ++w) {
    if (tids[w].load() == 0) continue;  // never ran a task
    cpu_set_t mask;
    ASSERT_EQ(sched_getaffinity(static_cast<pid_t>(tids[w].load()), sizeof(mask), &mask), 0);
    EXPECT_TRUE(CPU_EQUAL(&mask, &saved)) << "worker " << w;
  }
}

}  // namespace
}  // namespace gimbal
