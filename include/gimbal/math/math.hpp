// gimbal's math module: everything in one include.
//
// Conventions (CONVENTIONS.md has the full text):
//  - Direct3D's row vectors: v' = v * M; world * view * projection reads left to right.
//  - matrix4 is row-major with the translation in row 4 (_41 _42 _43); its bytes equal a
//    column-major GLM mat4 of the same transform.
//  - Left-handed: +x right, +y up, +z forward into the screen. Clockwise triangles face front.
//  - Angles in radians (DegToRad converts); clip-space depth in [0, 1].
//  - Screen space: x right, y down, pixel centres at integer + 0.5.
#pragma once

#include "gimbal/math/aabb3.hpp"
#include "gimbal/math/batch.hpp"
#include "gimbal/math/bsphere3.hpp"
#include "gimbal/math/color.hpp"
#include "gimbal/math/hit3.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/math/plane3.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/point4.hpp"
#include "gimbal/math/quat.hpp"
#include "gimbal/math/ray3.hpp"
#include "gimbal/math/scalar.hpp"
#include "gimbal/math/triangle3.hpp"
