#include "gimbal/view/input.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <ostream>

#include "gimbal/core/error.hpp"

namespace gimbal {
namespace {

struct KeyName {
  HeldKey key;
  std::string_view name;
};
constexpr std::array<KeyName, 7> kHeldNames = {{{kKeyForward, "w"},
                                                {kKeyLeft, "a"},
                                                {kKeyBack, "s"},
                                                {kKeyRight, "d"},
                                                {kKeyUp, "space"},
                                                {kKeyDown, "c"},
                                                {kKeyFast, "shift"}}};

struct ActionName {
  ViewAction action;
  std::string_view name;
};
constexpr std::array<ActionName, 13> kActionNames = {{{ViewAction::ShadeFlat, "1"},
                                                      {ViewAction::ShadeGouraud, "2"},
                                                      {ViewAction::ShadePhong, "3"},
                                                      {ViewAction::ShadeDepth, "4"},
                                                      {ViewAction::ShadeNormals, "5"},
                                                      {ViewAction::ToggleTextures, "t"},
                                                      {ViewAction::ToggleLightmaps, "l"},
                                                      {ViewAction::CycleCull, "b"},
                                                      {ViewAction::ToggleWalk, "f"},
                                                      {ViewAction::Screenshot, "f12"},
                                                      {ViewAction::ToggleHelp, "h"},
                                                      {ViewAction::Trace, "r"},
                                                      {ViewAction::Quit, "escape"}}};

std::vector<std::string_view> Fields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

bool ParseInt(std::string_view s, int lo, int hi, int& out) {
  if (s.empty() || s.size() > 7) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && out >= lo && out <= hi;
}

bool Fail(std::string* error, const std::string& what) {
  if (error) *error = what;
  return false;
}

}  // namespace

std::string FormatInputFrame(const InputFrame& f) {
  char seconds[32];
  std::snprintf(seconds, sizeof seconds, "%.9g", double(f.seconds));
  std::string held;
  for (const KeyName& k : kHeldNames)
    if (f.held & k.key) held += (held.empty() ? "" : "+") + std::string(k.name);
  std::string line = std::string(seconds) + " " + (held.empty() ? "-" : held) + " " +
                     std::to_string(f.mouseDx) + " " + std::to_string(f.mouseDy) + " " +
                     std::to_string(f.wheel);
  for (const InputEvent& e : f.events) {
    if (e.action == ViewAction::Resize) {
      line += " resize:" + std::to_string(e.width) + "x" + std::to_string(e.height);
      continue;
    }
    for (const ActionName& a : kActionNames)
      if (a.action == e.action) line += " key:" + std::string(a.name);
  }
  return line;
}

std::optional<InputFrame> ParseInputFrame(std::string_view line, std::string* error) {
  const std::vector<std::string_view> f = Fields(line);
  InputFrame frame;
  auto parse = [&]() -> bool {
    if (f.size() < 5)
      return Fail(error, "expected: seconds held mouse_dx mouse_dy wheel [action ...]");
    // The time step: strtod on a bounded copy (from_chars for floats is not in every library).
    if (f[0].size() > 30) return Fail(error, "the time step is too long a number");
    const std::string secondsText(f[0]);
    char* end = nullptr;
    const double seconds = std::strtod(secondsText.c_str(), &end);
    if (end != secondsText.c_str() + secondsText.size() || !(seconds > 0.0 && seconds <= 1.0))
      return Fail(error, "the time step '" + secondsText + "' is not a number in (0, 1]");
    frame.seconds = float(seconds);
    if (f[1] != "-") {
      size_t i = 0;
      while (i <= f[1].size()) {
        size_t j = f[1].find('+', i);
        if (j == std::string_view::npos) j = f[1].size();
        const std::string_view name = f[1].substr(i, j - i);
        bool known = false;
        for (const KeyName& k : kHeldNames)
          if (k.name == name) {
            if (frame.held & k.key) return Fail(error, "key '" + std::string(name) + "' twice");
            frame.held |= k.key;
            known = true;
          }
        if (!known) return Fail(error, "unknown held key '" + std::string(name) + "'");
        i = j + 1;
      }
    }
    if (!ParseInt(f[2], -999999, 999999, frame.mouseDx) ||
        !ParseInt(f[3], -999999, 999999, frame.mouseDy) ||
        !ParseInt(f[4], -999999, 999999, frame.wheel))
      return Fail(error, "mouse motion and wheel must be integers of at most 6 digits");
    for (size_t k = 5; k < f.size(); ++k) {
      const std::string_view a = f[k];
      if (a.substr(0, 4) == "key:") {
        bool known = false;
        for (const ActionName& n : kActionNames)
          if (n.name == a.substr(4)) {
            frame.events.push_back({n.action, 0, 0});
            known = true;
          }
        if (!known) return Fail(error, "unknown key '" + std::string(a.substr(4)) + "'");
      } else if (a.substr(0, 7) == "resize:") {
        const std::string_view size = a.substr(7);
        const size_t x = size.find('x');
        InputEvent e{ViewAction::Resize, 0, 0};
        if (x == std::string_view::npos || !ParseInt(size.substr(0, x), 1, 16384, e.width) ||
            !ParseInt(size.substr(x + 1), 1, 16384, e.height))
          return Fail(error,
                      "resize needs WxH with sides 1 to 16384, got '" + std::string(size) + "'");
        frame.events.push_back(e);
      } else {
        return Fail(error, "unknown action '" + std::string(a) + "'");
      }
    }
    return true;
  };
  if (!parse()) return std::nullopt;
  return frame;
}

std::vector<InputFrame> ReadInputRecording(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LoadError(path, "cannot open the input recording");
  std::vector<InputFrame> frames;
  std::string line;
  uint64_t number = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++number;
    if (line.size() > 4096) throw LoadError::AtLine(path, "line longer than 4096 bytes", number);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!header) {
      if (line != kInputHeader)
        throw LoadError::AtLine(path, "not a gimbal input recording (no 'gimbal-input 1')", number);
      header = true;
      continue;
    }
    if (line.find_first_not_of(" \t") == std::string::npos || line[0] == '#') continue;
    std::string error;
    std::optional<InputFrame> f = ParseInputFrame(line, &error);
    if (!f) throw LoadError::AtLine(path, error, number);
    if (frames.size() >= 10000000)
      throw LoadError::AtLine(path, "more than 10,000,000 frames", number);
    frames.push_back(std::move(*f));
  }
  if (!header) throw LoadError(path, "empty: not a gimbal input recording");
  return frames;
}

void WriteInputRecording(std::ostream& out, const std::vector<InputFrame>& frames) {
  out << kInputHeader << "\n# seconds held mouse_dx mouse_dy wheel [action ...]\n";
  for (const InputFrame& f : frames) out << FormatInputFrame(f) << "\n";
}

}  // namespace gimbal
