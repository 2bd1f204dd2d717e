// The streaming-store helpers copy exactly their bytes, whatever the alignment, and nothing
// around them.
#include "raster/streaming.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

namespace gimbal::detail {
namespace {

TEST(Streaming, CopyWritesExactlyItsBytesAtAnyAlignment) {
  std::array<uint8_t, 256> source{};
  for (size_t i = 0; i < source.size(); ++i) source[i] = static_cast<uint8_t>(i * 7 + 1);
  alignas(64) std::array<uint8_t, 320> target{};
  for (size_t offset = 0; offset < 32; offset += 4) {   // every 4-byte alignment, twice
    for (size_t bytes = 0; bytes <= 200; bytes += 4) {  // heads, bodies and tails of all sizes
      for (size_t from = 0; from < 8; from += 4) {      // the source need not be aligned
        target.fill(0xAB);
        StreamCopy(target.data() + offset, source.data() + from, bytes);
        _mm_sfence();
        for (size_t i = 0; i < target.size(); ++i) {
          const bool inside = i >= offset && i < offset + bytes;
          ASSERT_EQ(target[i], inside ? source[i - offset + from] : 0xAB)
              << "offset " << offset << ", " << bytes << " bytes, byte " << i;
        }
      }
    }
  }
}

TEST(Streaming, StoreWritesTheWholeValue) {
  struct alignas(64) Record {
    int32_t words[32];
  };
  Record value;
  for (int i = 0; i < 32; ++i) value.words[i] = i * 1000 + 17;
  std::vector<Record> records(3);
  for (Record& r : records) r.words[0] = -1;
  StreamStore(&records[1], value);
  _mm_sfence();
  for (int i = 0; i < 32; ++i) EXPECT_EQ(records[1].words[i], value.words[i]);
  EXPECT_EQ(records[0].words[0], -1);
  EXPECT_EQ(records[2].words[0], -1);
}

// Runs `frames` frames through the chooser, each taking `plainMs` or `streamingMs` by the way it
// chose; returns the choices.
std::vector<bool> Frames(StoreChooser& c, int frames, double plainMs, double streamingMs) {
  std::vector<bool> ways;
  for (int i = 0; i < frames; ++i) {
    const bool streaming = c.Next();
    c.Record(streaming ? streamingMs : plainMs);
    ways.push_back(streaming);
  }
  return ways;
}

TEST(Streaming, ChooserKeepsTheFasterWayAndFollowsAChange) {
  constexpr int kPeriod = static_cast<int>(StoreChooser::kPeriod);
  StoreChooser c(true);
  const std::vector<bool> first = Frames(c, 4 * kPeriod, 10.0, 8.0);  // streaming faster
  for (int i = 0; i < 4 * kPeriod; ++i) {
    const int phase = i % kPeriod;
    // The trials take one frame each way; the other frames after the first take the faster.
    const bool want = phase == 2 || (phase != 1 && i > 2);
    EXPECT_EQ(first[size_t(i)], want) << i;
  }
  // Streaming turns slower: the median of the last kPairs trials follows within half of them.
  const int settle = static_cast<int>(StoreChooser::kPairs / 2 + 1) * kPeriod;
  const std::vector<bool> second = Frames(c, settle + 2 * kPeriod, 10.0, 12.0);
  for (int i = settle; i < settle + 2 * kPeriod; ++i) {
    const int phase = i % kPeriod;
    EXPECT_EQ(second[size_t(i)], phase == 2) << i;
  }
  // One thread: plain stores always.
  StoreChooser off(false);
  for (const bool way : Frames(off, 2 * kPeriod, 10.0, 1.0)) EXPECT_FALSE(way);
}

}  // namespace
}  // namespace gimbal::detail
