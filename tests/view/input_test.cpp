// The viewer's input recordings: every frame reads back as written, and bad lines are errors
// naming the file and the line.
#include "gimbal/view/input.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "gimbal/core/error.hpp"

namespace gimbal {
namespace {

std::string TempFile(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("gimbal_input_" + name);
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

TEST(Input, FramesRoundTripExactly) {
  std::mt19937 rng(3);
  std::vector<InputFrame> frames;
  for (int i = 0; i < 500; ++i) {
    InputFrame f;
    f.seconds = std::uniform_real_distribution<float>(1e-4f, 1.0f)(rng);
    f.held = rng() & 0x7Fu;
    f.mouseDx = int(rng() % 2001) - 1000;
    f.mouseDy = int(rng() % 2001) - 1000;
    f.wheel = int(rng() % 7) - 3;
    for (uint32_t k = rng() % 4; k > 0; --k) {
      const auto a = ViewAction(rng() % 14);
      f.events.push_back(a == ViewAction::Resize
                             ? InputEvent{a, int(rng() % 4000) + 1, int(rng() % 3000) + 1}
                             : InputEvent{a, 0, 0});
    }
    frames.push_back(f);
  }
  std::ostringstream out;
  WriteInputRecording(out, frames);
  const std::string path = TempFile("roundtrip.txt", out.str());
  const std::vector<InputFrame> back = ReadInputRecording(path);
  ASSERT_EQ(back.size(), frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(back[i], frames[i]) << FormatInputFrame(frames[i]);
    EXPECT_EQ(back[i].seconds, frames[i].seconds);  // the same float, bit for bit
  }
}

TEST(Input, TheDocumentedExampleParses) {
  const auto a = ParseInputFrame("0.0166666675 w+shift 12 -3 0");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->held, uint32_t(kKeyForward | kKeyFast));
  EXPECT_EQ(a->mouseDx, 12);
  EXPECT_EQ(a->mouseDy, -3);
  const auto b = ParseInputFrame("0.0166666675 - 0 0 1 key:f resize:800x600");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->held, 0u);
  EXPECT_EQ(b->wheel, 1);
  ASSERT_EQ(b->events.size(), 2u);
  EXPECT_EQ(b->events[0].action, ViewAction::ToggleWalk);
  EXPECT_EQ(b->events[1], (InputEvent{ViewAction::Resize, 800, 600}));
}

TEST(Input, BadLinesSayWhatIsWrong) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"0.016 w 0 0", "expected"},
      {"0 w 0 0 0", "time step"},
      {"2 w 0 0 0", "time step"},
      {"nan w 0 0 0", "time step"},
      {"0.016x w 0 0 0", "time step"},
      {"0.016 q 0 0 0", "unknown held key 'q'"},
      {"0.016 w+w 0 0 0", "twice"},
      {"0.016 w+ 0 0 0", "unknown held key ''"},
      {"0.016 w 1.5 0 0", "integers"},
      {"0.016 w 0 9999999 0", "integers"},
      {"0.016 w 0 0 0 key:z", "unknown key 'z'"},
      {"0.016 w 0 0 0 resize:0x5", "resize"},
      {"0.016 w 0 0 0 resize:800", "resize"},
      {"0.016 w 0 0 0 jump", "unknown action"},
  };
  for (const auto& [line, what] : bad) {
    std::string error;
    EXPECT_FALSE(ParseInputFrame(line, &error)) << line;
    EXPECT_NE(error.find(what), std::string::npos) << line << " -> " << error;
  }
}

TEST(Input, RecordingErrorsNameTheFileAndLine) {
  const std::string path = TempFile("bad.txt", "gimbal-input 1\n# comment\n\n0.01 - 0 0 0\nzz\n");
  try {
    ReadInputRecording(path);
    FAIL() << "no error";
  } catch (const LoadError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("(at line 5)"), std::string::npos) << what;
  }
  EXPECT_THROW(ReadInputRecording(TempFile("noheader.txt", "0.01 - 0 0 0\n")), LoadError);
  EXPECT_THROW(ReadInputRecording(TempFile("empty.txt", "")), LoadError);
  EXPECT_THROW(
      ReadInputRecording(TempFile("long.txt", "gimbal-input 1\n" + std::string(5000, '1'))),
      LoadError);
  EXPECT_THROW(ReadInputRecording("/nonexistent/gimbal.rec"), LoadError);
  EXPECT_TRUE(
      ReadInputRecording(TempFile("crlf.txt", "gimbal-input 1\r\n0.5 a 1 2 3\r\n")).size() == 1);
}

}  // namespace
}  // namespace gimbal
