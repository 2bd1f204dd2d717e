// Cube maps: six square textures around a point, looked up by direction (Material::skyFaces).
// Faces are numbered +x, -x, +y, -y, +z, -z of the world frame and seen from inside the cube:
// face f's texel (u, v) (v = 0 the top row, as every Texture) looks along
//   axis + (2u - 1) right + (1 - 2v) up,
// with (right, up) as a viewer looking along the axis sees them in gimbal's left-handed frame:
//   +z: (+x, +y)   -z: (-x, +y)   +x: (-z, +y)   -x: (+z, +y)   +y: (+x, -z)   -y: (+x, +z).
// CubeLookup and CubeDirection are each other's inverse (up to the direction's length).
#pragma once

#include <array>
#include <cmath>

#include "gimbal/math/point3.hpp"

namespace gimbal {

struct CubeFaceFrame {
  point3 axis, right, up;
};

inline const std::array<CubeFaceFrame, 6>& CubeFrames() {
  static const std::array<CubeFaceFrame, 6> kFrames = {{
      {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}},
      {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
      {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}},
      {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
      {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},
      {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}},
  }};
  return kFrames;
}

// The direction of face `face`'s point (u, v), not normalized.
inline point3 CubeDirection(int face, float u, float v) {
  const CubeFaceFrame& f = CubeFrames()[size_t(face)];
  return f.axis + f.right * (2.0f * u - 1.0f) + f.up * (1.0f - 2.0f * v);
}

struct CubeTexel {
  int face = 4;
  float u = 0.5f, v = 0.5f;
};

// The face and (u, v) in [0, 1] that direction `d` looks at: the face of its largest
// component (ties: x before y before z). A zero or non-finite direction gives face +z's centre.
inline CubeTexel CubeLookup(const point3& d) {
  const float ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
  CubeTexel c;
  float m;
  if (ax >= ay && ax >= az) {
    c.face = d.x >= 0.0f ? 0 : 1;
    m = ax;
  } else if (ay >= az) {
    c.face = d.y >= 0.0f ? 2 : 3;
    m = ay;
  } else {
    c.face = d.z >= 0.0f ? 4 : 5;
    m = az;
  }
  if (!(m > 0.0f) || !std::isfinite(m)) return {};
  const CubeFaceFrame& f = CubeFrames()[size_t(c.face)];
  c.u = std::fmin(std::fmax(0.5f * ((d * f.right) / m + 1.0f), 0.0f), 1.0f);
  c.v = std::fmin(std::fmax(0.5f * (1.0f - (d * f.up) / m), 0.0f), 1.0f);
  return c;
}

}  // namespace gimbal
