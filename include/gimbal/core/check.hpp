// Always-on invariant checks. GIMBAL_CHECK guards programming errors (never bad input, which
// gets an error value): on failure it prints the condition and location and aborts.
// GIMBAL_DCHECK is the same in debug builds and compiles to nothing with NDEBUG.
#pragma once

namespace gimbal::detail {
[[noreturn]] void CheckFailed(const char* condition, const char* file, int line);
}  // namespace gimbal::detail

#define GIMBAL_CHECK(cond) \
  ((cond) ? static_cast<void>(0) : ::gimbal::detail::CheckFailed(#cond, __FILE__, __LINE__))

#ifdef NDEBUG
#define GIMBAL_DCHECK(cond) static_cast<void>(0)
#else
#define GIMBAL_DCHECK(cond) GIMBAL_CHECK(cond)
#endif
