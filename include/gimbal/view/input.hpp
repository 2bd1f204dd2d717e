// What the viewer's user does in one frame, without a window: the keys held, the mouse's
// motion, the wheel and the one-shot actions of keys pressed, with the frame's time step. A
// recording of frames replays a run exactly: the same time steps and the same input give the
// same camera, so a replay is deterministic.
//
// The recording format (`gimbal view --record FILE`), plain text, one line per frame:
//
//   gimbal-input 1
//   # seconds held mouse_dx mouse_dy wheel [action ...]
//   0.0166666675 w+shift 12 -3 0
//   0.0166666675 - 0 0 1 key:f resize:800x600
//
// - `seconds`: the time step, a decimal number written with 9 significant digits, so that it
//   reads back as the same float; above 0 and at most 1.
// - `held`: `-`, or the keys held down joined by `+`, each at most once: w, a, s, d (forward,
//   left, back, right), space (up, or jump when walking), c (down), shift (faster).
// - `mouse_dx`, `mouse_dy`: the relative motion in pixels (x right, y down); `wheel`: the
//   wheel's clicks (up positive). Integers of at most 6 digits.
// - actions, in the order they happened: `key:NAME` for a key pressed, NAME one of 1, 2, 3, 4,
//   5 (flat, Gouraud, Phong, depth, normals), t (textures), l (lightmaps), b (cull mode), f
//   (walk or fly), f12 (screenshot), h (help), r (traced view), escape (quit); `resize:WxH`, the
//   window's new size, each side 1 to 16384.
// Blank lines and lines starting with `#` are skipped. Anything else is an error naming the file
// and the line.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gimbal {

// Keys held down, as bits of InputFrame::held.
enum HeldKey : uint32_t {
  kKeyForward = 1u << 0,  // W
  kKeyLeft = 1u << 1,     // A
  kKeyBack = 1u << 2,     // S
  kKeyRight = 1u << 3,    // D
  kKeyUp = 1u << 4,       // Space: up when flying, jump when walking
  kKeyDown = 1u << 5,     // C
  kKeyFast = 1u << 6,     // Shift
};

enum class ViewAction {
  ShadeFlat,
  ShadeGouraud,
  ShadePhong,
  ShadeDepth,
  ShadeNormals,
  ToggleTextures,
  ToggleLightmaps,
  CycleCull,
  ToggleWalk,
  Screenshot,
  ToggleHelp,
  Trace,
  Quit,
  Resize,
};

struct InputEvent {
  ViewAction action = ViewAction::Quit;
  int width = 0, height = 0;  // Resize: the new size
  bool operator==(const InputEvent&) const = default;
};

struct InputFrame {
  float seconds = 1.0f / 60.0f;
  uint32_t held = 0;
  int mouseDx = 0, mouseDy = 0, wheel = 0;
  std::vector<InputEvent> events;
  bool operator==(const InputFrame&) const = default;
};

// One line of the format above (no newline).
std::string FormatInputFrame(const InputFrame& frame);
// Parses one frame's line; on failure returns nothing and sets `error` to what is wrong.
std::optional<InputFrame> ParseInputFrame(std::string_view line, std::string* error = nullptr);

// The header line, "gimbal-input 1".
inline constexpr std::string_view kInputHeader = "gimbal-input 1";

// Reads a whole recording; throws LoadError naming `path` and the line for bad input. At most
// 10,000,000 frames.
std::vector<InputFrame> ReadInputRecording(const std::string& path);
// Writes a recording (header and frames) to `out`.
void WriteInputRecording(std::ostream& out, const std::vector<InputFrame>& frames);

}  // namespace gimbal
