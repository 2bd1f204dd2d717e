// The .gbsp file: a saved tree loads back to the same bytes and answers queries as the built
// one; every prefix of a file, random byte changes, forged counts and broken trees get a
// LoadError (or, for changes that leave a valid file, a tree that queries safely).
#include "gimbal/bsp/bsp_file.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "gimbal/core/error.hpp"
#include "gimbal/scene/primitives.hpp"

namespace gimbal {
namespace {

Scene TwoShapes() {
  Scene s;
  s.meshes.push_back(Sphere(1.0f, 10, 5));
  s.meshes.push_back(Box({0.5f, 0.5f, 0.5f}));
  s.instances.push_back({0, matrix4::Identity});
  s.instances.push_back({1, matrix4::Translation({2.0f, 0.0f, 0.0f})});
  return s;
}

// Queries that read every part of a tree: rays, points, spheres and the painter's order.
void Exercise(const BspTree& tree, uint32_t seed, std::vector<float>* trace = nullptr) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::vector<uint32_t> order;
  for (int i = 0; i < 200; ++i) {
    const point3 p(u(gen), u(gen), u(gen)), q(u(gen), u(gen), u(gen));
    const auto h = tree.Intersect(ray3(p, q - p));
    const auto c = tree.Contact(bSphere3(p, 0.5f));
    const bool solid = tree.IsSolid(p), any = tree.IntersectP(ray3(p, q - p));
    tree.BackToFront(p, order);
    if (trace) {
      trace->push_back(h ? h->t : -1.0f);
      trace->push_back(h ? float(h->primitive) : -1.0f);
      trace->push_back(c ? c->depth : -1.0f);
      trace->push_back(float(solid) + 2.0f * float(any) + 4.0f * float(order.size()));
      if (!order.empty()) trace->push_back(float(order.front()));
    }
  }
}

TEST(BspFile, RoundTripKeepsTheTreeAndItsAnswers) {
  const Scene scene = TwoShapes();
  const BspTree tree = BspTree::Build(scene);
  const std::vector<uint8_t> bytes = SaveBspToMemory(tree);
  const BspTree back = LoadBspFromMemory("mem.gbsp", bytes);
  EXPECT_EQ(SaveBspToMemory(back), bytes);
  const BspStats &a = tree.Stats(), &b = back.Stats();
  EXPECT_EQ(a.nodes, b.nodes);
  EXPECT_EQ(a.emptyLeaves, b.emptyLeaves);
  EXPECT_EQ(a.solidLeaves, b.solidLeaves);
  EXPECT_EQ(a.maxDepth, b.maxDepth);
  EXPECT_EQ(a.polygonsIn, b.polygonsIn);
  EXPECT_EQ(a.polygonsOut, b.polygonsOut);
  EXPECT_EQ(a.splits, b.splits);
  EXPECT_EQ(a.closed, b.closed);
  EXPECT_EQ(a.buildMs, b.buildMs);
  EXPECT_EQ(tree.Epsilon(), back.Epsilon());
  const uint32_t torusFirst = uint32_t(scene.meshes[0].TriangleCount());
  EXPECT_EQ(back.SourceOf(torusFirst + 3).instance, 1u);
  EXPECT_EQ(back.SourceOf(torusFirst + 3).triangle, 3u);
  std::vector<float> want, got;
  Exercise(tree, 1, &want);
  Exercise(back, 1, &got);
  EXPECT_EQ(want, got);

  // Through a file, and an empty tree too.
  const std::string path =
      (std::filesystem::temp_directory_path() / "gimbal_bsp_file_test.gbsp").string();
  SaveBsp(tree, path);
  EXPECT_EQ(SaveBspToMemory(LoadBsp(path)), bytes);
  std::filesystem::remove(path);
  const BspTree empty = BspTree::Build(std::span<const triangle3>{});
  EXPECT_TRUE(LoadBspFromMemory("empty", SaveBspToMemory(empty)).Empty());
}

void ExpectLoadError(const std::vector<uint8_t>& bytes, const std::string& part) {
  try {
    LoadBspFromMemory("bad.gbsp", bytes);
    ADD_FAILURE() << "loaded; expected an error containing '" << part << "'";
  } catch (const LoadError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("bad.gbsp: ", 0), 0u) << what;
    EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

TEST(BspFile, RefusesWhatIsWrongByName) {
  const std::vector<uint8_t> good = SaveBspToMemory(BspTree::Build(TwoShapes()));
  ExpectLoadError({}, "no GBSP magic");
  ExpectLoadError({'G', 'B', 'S', 'X'}, "no GBSP magic");
  std::vector<uint8_t> b = good;
  b[4] = 9;
  ExpectLoadError(b, "unsupported .gbsp version 9");
  // A forged node count asks for 2^40 bytes: refused before anything is allocated.
  b = good;
  const uint64_t huge = 1ull << 34;
  std::memcpy(b.data() + 8, &huge, 8);
  ExpectLoadError(b, "is too large");
  const uint64_t more = 1000;
  std::memcpy(b.data() + 8, &more, 8);
  ExpectLoadError(b, "the counts need");
  // Node 0's front child pointing at itself (a cycle) and node 1's pointing back at node 0.
  const size_t header = 4 + 4 + 6 * 8 + 4 + 3 * 8 + 4 + 8;
  b = good;
  const int32_t zero = 0;
  std::memcpy(b.data() + header + 16, &zero, 4);
  ExpectLoadError(b, "is not a later node or a leaf");
  b = good;
  std::memcpy(b.data() + header + 64 + 16, &zero, 4);
  ExpectLoadError(b, "is not a later node or a leaf");
  // A NaN plane and a plane whose normal is not unit length.
  b = good;
  const float nan = std::numeric_limits<float>::quiet_NaN(), two = 2.0f;
  std::memcpy(b.data() + header, &nan, 4);
  ExpectLoadError(b, "not a finite number");
  b = good;
  std::memcpy(b.data() + header, &two, 4);
  ExpectLoadError(b, "not unit length");
  // Every truncation.
  for (size_t n = 0; n < good.size(); ++n) {
    try {
      LoadBspFromMemory("cut.gbsp", std::span<const uint8_t>(good.data(), n));
      ADD_FAILURE() << "a file cut to " << n << " bytes loaded";
    } catch (const LoadError&) {
    }
  }
  EXPECT_THROW(LoadBsp("/nonexistent/tree.gbsp"), LoadError);
}

TEST(BspFile, RandomChangesLoadSafelyOrAreRefused) {
  const std::vector<uint8_t> good = SaveBspToMemory(BspTree::Build(TwoShapes()));
  std::mt19937 gen(99);
  int refused = 0, loaded = 0;
  for (int i = 0; i < 3000; ++i) {
    std::vector<uint8_t> b = good;
    const int changes = 1 + i % 4;
    for (int k = 0; k < changes; ++k)
      b[std::uniform_int_distribution<size_t>(0, b.size() - 1)(gen)] = uint8_t(gen());
    try {
      const BspTree t = LoadBspFromMemory("fuzz.gbsp", b);
      Exercise(t, uint32_t(i));  // what loads must query without crashing (ASan watches)
      ++loaded;
    } catch (const LoadError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 100);
  EXPECT_GT(loaded, 100);  // changed coordinates still make a valid file
}

}  // namespace
}  // namespace gimbal
