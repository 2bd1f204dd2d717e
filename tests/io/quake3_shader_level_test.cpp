// Quake III levels with their shader scripts: the counts of tests/oracles/quake3_shaders.py
// (an independent reader of the same archives: its EXPECTED dict holds these numbers), the
// materials a few known shaders become, and sky surfaces drawn with their sky.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "gimbal/io/quake3.hpp"
#include "gimbal/raster/renderer.hpp"
#include "gimbal/shade/view.hpp"

namespace gimbal {
namespace {

const std::string kBase = GIMBAL_DATA_DIR "/usr/share/games/openarena/baseoa/";
const std::string kMaps = kBase + "pak1-maps.pk3";

#define REQUIRE_DATA() \
  if (!std::filesystem::exists(kMaps)) GTEST_SKIP() << "run scripts/fetch-data for " << kMaps

struct Want {
  const char* map;
  size_t used, resolved, missing, opaque, blended, sky, nodraw;
};

// From quake3_shaders.py: 57 scripts define 1,387 distinct shader names.
TEST(Quake3Shaders, CountsMatchIndependentReader) {
  REQUIRE_DATA();
  const Want wants[] = {
      {"oa_dm1", 31, 31, 0, 841, 49, 0, 2},
      {"ctf_inyard", 55, 55, 0, 4774, 89, 9, 4},
      {"oa_spirit3", 48, 45, 3, 3053, 79, 11, 4},
      {"oa_dm4", 24, 24, 0, 1031, 5, 2, 0},
  };
  for (const Want& w : wants) {
    Quake3Options o;
    o.patchLevel = 1;
    Quake3Stats st;
    LoadQuake3(kMaps + ":maps/" + w.map + ".bsp", o, &st);
    EXPECT_EQ(st.shaderScripts, 57u) << w.map;
    EXPECT_EQ(st.shadersParsed, 1387u) << w.map;
    EXPECT_EQ(st.texturesResolved + st.texturesMissing, w.used) << w.map;
    EXPECT_EQ(st.texturesResolved, w.resolved) << w.map;
    EXPECT_EQ(st.texturesMissing, w.missing) << w.map;
    EXPECT_EQ(st.opaqueFaces, w.opaque) << w.map;
    EXPECT_EQ(st.blendedFaces, w.blended) << w.map;
    EXPECT_EQ(st.skyFaces, w.sky) << w.map;
    EXPECT_EQ(st.nodrawFaces, w.nodraw) << w.map;
    for (const std::string& warning : st.shaderWarnings) ADD_FAILURE() << warning;
  }
}

// oa_spirit3's sky (textures/skies/toxicskytim_dm7: surfaceparm sky, first stage multsky1.tga
// with tcMod scale 2 3) is its image, unlit, never white or the checker; and drawn, no pixel of
// it is the plain white the level once showed there.
TEST(Quake3Shaders, SkyShowsItsImage) {
  REQUIRE_DATA();
  Quake3Options o;
  o.patchLevel = 1;
  Scene s = LoadQuake3(kMaps + ":maps/oa_spirit3.bsp", o);
  size_t skies = 0;
  for (Material& m : s.materials) {
    if (!m.sky) {
      m.nodraw = true;  // below: only the sky is drawn
      continue;
    }
    ++skies;
    ASSERT_GE(m.diffuseTexture, 0);
    EXPECT_EQ(s.textures[size_t(m.diffuseTexture)].name, "textures/skies/multsky1");
    ASSERT_GE(m.lightmap, 0);
    EXPECT_EQ(s.textures[size_t(m.lightmap)].Width(), 1);  // unlit: a tint
  }
  EXPECT_GT(skies, 0u);
  RenderOptions ro;
  ro.width = 160;
  ro.height = 90;
  ro.threads = 2;
  size_t drawn = 0, white = 0;
  for (const Camera& c : s.cameras) {
    Renderer r(ro);
    Image out;
    ImageF depth;
    Camera up = c;
    up.target = c.eye + point3(0.0f, 1.0f, 0.0f);  // looking up, where the sky is
    up.up = {0.0f, 0.0f, 1.0f};
    r.Render(s, MakeView(up, ro.width, ro.height), out, &depth);
    for (size_t i = 0; i < out.pixels.size(); ++i) {
      if (!(depth.data[i] < 1.0f)) continue;
      ++drawn;
      white += (out.pixels[i] & 0xFFFFFFu) == 0xFFFFFFu;
    }
  }
  EXPECT_GT(drawn, 1000u);
  EXPECT_EQ(white, 0u);
}

// Known shaders: common/caulk-like nodraw, a blended one, and a two-sided one exist in the
// levels; their materials say so.
TEST(Quake3Shaders, MaterialsCarryTheShadersKinds) {
  REQUIRE_DATA();
  Quake3Options o;
  o.patchLevel = 1;
  Quake3Stats st;
  const Scene s = LoadQuake3(kMaps + ":maps/ctf_inyard.bsp", o, &st);
  size_t blended = 0, nodraw = 0, sky = 0;
  for (const Material& m : s.materials) {
    blended += m.blend != BlendMode::Opaque;
    nodraw += m.nodraw;
    sky += m.sky;
    if (m.nodraw) {
      EXPECT_EQ(m.diffuseTexture, -1) << m.name;
    } else {
      ASSERT_GE(m.diffuseTexture, 0) << m.name;
      EXPECT_NE(s.textures[size_t(m.diffuseTexture)].name, "checker") << m.name;
    }
  }
  EXPECT_GT(blended, 0u);
  EXPECT_GT(nodraw, 0u);
  EXPECT_GT(sky, 0u);
}

}  // namespace
}  // namespace gimbal

namespace gimbal {
namespace {

// q3dm6ish's sky (textures/skies/xtoxicsky_q3ctf3: skyParms env/moon1/moon1) becomes a cube
// from the farbox's six images; oa_spirit3's (skyParms full, no such images) one from its
// first stage on a dome. Neither has a plain white texel.
TEST(Quake3Shaders, SkiesBecomeCubeMaps) {
  REQUIRE_DATA();
  for (const char* map : {"q3dm6ish", "oa_spirit3"}) {
    Quake3Options o;
    o.patchLevel = 1;
    const Scene s = LoadQuake3(kMaps + ":maps/" + map + ".bsp", o);
    size_t skies = 0;
    for (const Material& m : s.materials) {
      if (!m.sky) continue;
      ++skies;
      for (const int f : m.skyFaces) {
        ASSERT_GE(f, 0) << map << " " << m.name;
        const Texture& t = s.textures[size_t(f)];
        EXPECT_EQ(t.Width(), 256);
        size_t white = 0;
        for (const uint32_t texel : t.levels[0].texels) white += (texel & 0xFFFFFFu) == 0xFFFFFFu;
        EXPECT_EQ(white, 0u) << map;
      }
    }
    EXPECT_GT(skies, 0u) << map;
  }
}

}  // namespace
}  // namespace gimbal
