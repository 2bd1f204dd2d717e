// The .gbsp file: a built BspTree, saved so that a level or a model need not be built again.
//
// Layout (little-endian, every field 4 or 8 bytes, no padding):
//   "GBSP", version (u32, 1), then the counts (u64 each): nodes, polygons, vertices, triangle
//   refs, triangles, instances; epsilon (f32); the stats that the structure does not give back
//   (polygonsIn, degenerate, splits: u64; closed: u32; buildMs: f64); then the arrays:
//   nodes (plane n.x n.y n.z d, front back as i32, first and count of pieces and of refs as
//   u32, bounds min xyz max xyz: 64 bytes), polygons (first vertex, count, triangle: u32),
//   vertices (xyz f32), triangle refs (u32), triangles (9 f32), instance first triangles (u32).
//
// Loading checks everything a query relies on and throws LoadError naming the file and what is
// wrong: the magic and the version, the counts against the file's size before anything is
// allocated (so a short or forged file cannot ask for gigabytes), every index and range, that
// the nodes form one tree (each child after its parent and the child of exactly one node),
// finite planes, vertices and bounds, and pieces of at least three vertices. The node, leaf
// and depth statistics are recomputed from the structure rather than trusted.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "gimbal/bsp/bsp_tree.hpp"

namespace gimbal {

constexpr uint32_t kBspFileVersion = 1;

std::vector<uint8_t> SaveBspToMemory(const BspTree& tree);
// Throws std::runtime_error naming the path when it cannot be written.
void SaveBsp(const BspTree& tree, const std::string& path);

// `name` is used in error messages.
BspTree LoadBspFromMemory(const std::string& name, std::span<const uint8_t> bytes);
BspTree LoadBsp(const std::string& path);

}  // namespace gimbal
