// Private to the scheduler and its tests: where a worker moves when it shares a CPU with another
// of its pool's threads.
#pragma once

#include <sched.h>

#include <span>

namespace gimbal::detail {

// Whether another of the pool's threads (`others`, -1 where not known) is on CPU `mine`.
inline bool SharesCpu(int mine, std::span<const int> others) {
  if (mine < 0) return false;
  for (const int c : others)
    if (c == mine) return true;
  return false;
}

// The CPUs of `allowed` that none of the pool's threads is on: `mine` (the moving thread's) and
// `others` (-1 where not known). Empty when every allowed CPU has one of them, and when no
// other thread shares `mine` (then there is nothing to gain by moving).
cpu_set_t FreeCpus(const cpu_set_t& allowed, int mine, std::span<const int> others);

// Moves the calling thread to one of `target`'s CPUs (a subset of its affinity mask `allowed`):
// narrowing the mask to `target` moves it at once, and widening it back to `allowed` leaves it
// there, free to be moved by the kernel as before. The CPU it was on while narrowed, or -1 if
// the mask could not be set (then it is left as it was).
int MoveWithin(const cpu_set_t& target, const cpu_set_t& allowed);

}  // namespace gimbal::detail
