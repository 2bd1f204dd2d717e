// Streaming (non-temporal) stores: they write memory without first taking each line from
// whichever cache holds it (a plain store reads the line in, from another core if that core
// read it last). The caller fences with _mm_sfence before another thread reads what they wrote.
#pragma once

#include <emmintrin.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace gimbal::detail {

// Stores `value` at `to`, 16 bytes at a time (T: 16-byte aligned, a multiple of 16 bytes).
template <class T>
inline void StreamStore(T* to, const T& value) {
  static_assert(std::is_trivially_copyable_v<T> && alignof(T) % 16 == 0 && sizeof(T) % 16 == 0);
  const auto* from = reinterpret_cast<const __m128i*>(&value);
  for (size_t i = 0; i < sizeof(T) / 16; ++i)
    _mm_stream_si128(reinterpret_cast<__m128i*>(to) + i, _mm_load_si128(from + i));
}

// Copies `bytes` (a multiple of 4) to `to` (4-byte aligned): 16 bytes at a time from the first
// 16-byte boundary of `to`, 4 at a time before it and after the last.
inline void StreamCopy(void* to, const void* from, size_t bytes) {
  auto* d = static_cast<char*>(to);
  const auto* f = static_cast<const char*>(from);
  auto word = [&](size_t at) {
    int w;
    std::memcpy(&w, f + at, 4);
    _mm_stream_si32(reinterpret_cast<int*>(d + at), w);
  };
  size_t at = 0;
  for (; at < bytes && reinterpret_cast<uintptr_t>(d + at) % 16 != 0; at += 4) word(at);
  for (; at + 16 <= bytes; at += 16)
    _mm_stream_si128(reinterpret_cast<__m128i*>(d + at),
                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(f + at)));
  for (; at < bytes; at += 4) word(at);
}

// Picks plain or streaming stores for each frame of the renderer (its vertex and setup stages)
// from frame times: every kPeriod frames it renders one frame each way (frames 1 and 2 of the
// period), and uses the way whose frames were faster in the last kPairs such pairs (the median
// of their ratios), so that it follows the machine when that changes. Only the timing depends
// on it: both ways write the same bytes.
class StoreChooser {
 public:
  static constexpr uint64_t kPeriod = 16;
  static constexpr size_t kPairs = 5;

  explicit StoreChooser(bool enabled) : enabled_(enabled) {}
  bool Next() {  // the way to render the next frame
    if (!enabled_) return false;
    const uint64_t phase = frame_++ % kPeriod;
    current_ = phase == 1 ? false : phase == 2 ? true : streaming_;
    trial_ = phase == 1 || phase == 2;  // frame 0 grows the buffers: not a fair trial
    return current_;
  }
  void Record(double ms) {  // the frame Next chose took `ms`
    if (!enabled_ || !trial_) return;
    if (!current_) {
      plainMs_ = ms;
      return;
    }
    if (!(plainMs_ > 0.0)) return;
    ratios_[pairs_++ % kPairs] = ms / plainMs_;
    std::array<double, kPairs> r = ratios_;
    const size_t n = std::min<size_t>(pairs_, kPairs);
    std::nth_element(r.begin(), r.begin() + ptrdiff_t(n / 2), r.begin() + ptrdiff_t(n));
    streaming_ = r[n / 2] < 1.0;
  }

 private:
  bool enabled_;
  bool streaming_ = false, current_ = false, trial_ = false;  // plain until measured
  uint64_t frame_ = 0;
  size_t pairs_ = 0;
  double plainMs_ = 0.0;
  std::array<double, kPairs> ratios_{};
};

}  // namespace gimbal::detail
