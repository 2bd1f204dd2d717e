// Primitive mesh generators: sphere, box, torus, plane, cylinder and cone, centred on the origin
// in gimbal's left-handed, Y-up frame, and the Utah teapot standing on y = 0.
//
// Every mesh has positions, unit normals, uv0 and indices, and one MeshRange over all its
// triangles with the given material index. Front faces point outward: each triangle is
// clockwise seen from outside, so (b - a) ^ (c - a) points away from the solid. The closed
// shapes (all but Plane and Teapot) are watertight by position: vertices are duplicated only
// where a normal or a texture coordinate changes (seams, hard edges, poles), and duplicates
// carry bit-identical positions. No triangle is degenerate.
//
// Invalid parameters (zero or too few segments, non-positive or non-finite sizes) are
// programming errors and fail GIMBAL_CHECK.
#pragma once

#include <array>

#include "gimbal/math/point3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

// UV sphere of `radius`: `slices` >= 3 segments around y, `stacks` >= 2 from the +y pole to
// the -y pole. The pole rows hold one vertex per slice (u at the slice centre) and one
// triangle per slice, so there are no degenerate triangles. u runs 0..1 around y from +x
// toward +z, v 0..1 from the +y pole down. Normals are radial.
Mesh Sphere(float radius, int slices, int stacks, int material = 0);

// Axis-aligned box from -halfExtents to +halfExtents (each component > 0): 24 vertices (four
// per face, hard normals along the axes), 12 triangles, each face mapped to the full 0..1
// texture square.
Mesh Box(const point3& halfExtents, int material = 0);

// Ring torus around the y axis: the tube's centre line is the circle of `majorRadius` in the
// y = 0 plane, its cross-section a circle of `minorRadius` (0 < minorRadius < majorRadius).
// `majorSegments` >= 3 around y, `minorSegments` >= 3 around the tube. u runs around y, v
// around the tube; normals point from the tube's centre line.
Mesh Torus(float majorRadius, float minorRadius, int majorSegments, int minorSegments,
           int material = 0);

// Rectangle in the y = 0 plane facing +y: x in [-width/2, width/2], z in [-depth/2, depth/2],
// split into divisionsX x divisionsZ quads (each >= 1). u runs with +x, v from +z to -z (the
// texture reads upright seen from above with +z up the screen). Not closed.
Mesh Plane(float width, float depth, int divisionsX = 1, int divisionsZ = 1, int material = 0);

// Closed cylinder around the y axis, y in [-height/2, height/2], with `segments` >= 3 around
// it: a smooth side (radial normals, u around, v from top to bottom) and two flat caps (normals
// +y and -y, planar disc mapping).
Mesh Cylinder(float radius, float height, int segments, int material = 0);

// Closed cone around the y axis: apex at y = +height/2, base disc of `radius` at y = -height/2,
// `segments` >= 3 around it. The side has smooth normals tilted by the slope (the apex holds
// one vertex per segment, normal at the segment's centre angle); the base is a flat cap facing
// -y.
Mesh Cone(float radius, float height, int segments, int material = 0);

// The Utah teapot, `size` high: Newell's 32 bicubic Bezier patches (rim, body, handle, spout,
// lid and the usual four bottom patches). It stands on y = 0 with the knob's top at y = size,
// its body turns about the y axis (widest radius 2/3.15 of size, across z), the spout points
// toward +x and the handle toward -x, and it is symmetric about z = 0.
//
// Each patch is evaluated on a `tessellation` x `tessellation` grid of quads (2..1024; at 1 the
// spout's tip would vanish, its corners being collinear), two triangles each, with normals from
// the patch's partial derivatives; where a derivative vanishes (the knob's top, the bottom's
// centre) the normal is taken just inside the patch. uv is the patch's own (v, u), so every
// patch maps the full texture square. The zero-area triangles at those two points are dropped:
// 64 n^2 - 8 n triangles for tessellation n. Patch borders duplicate their vertices (uv differs)
// with bit-identical positions. Not closed, as in the data: the spout's tip is open, a small gap
// separates the lid from the rim, and the handle and spout run into the body.
Mesh Teapot(float size, int tessellation = 8, int material = 0);

// Patch `patch` (0..kTeapotPatchCount-1) of the teapot as 4 x 4 control points, row-major (the
// row index runs along the patch's u, the column along v), placed and scaled as Teapot(size).
inline constexpr int kTeapotPatchCount = 32;
std::array<point3, 16> TeapotPatch(int patch, float size);

}  // namespace gimbal
