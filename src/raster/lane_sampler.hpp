// The SIMD samplers' helpers over the scalar reference (gimbal/shade/texture_sampler.hpp):
// which levels they can address across the lanes, and their lane-by-lane fallback.
#pragma once

#include <cstdint>

#include "gimbal/scene/scene.hpp"
#include "gimbal/shade/texture_sampler.hpp"

namespace gimbal::detail {

// Whether the SIMD samplers can address level `l` across the lanes: a power-of-two row length
// (a shift) and, per axis, repeat over a power of two (a mask) or clamp.
inline bool LaneAddressable(const Texture& tex, const Texture::Level& l) {
  auto axis = [](WrapMode mode, int n) {
    return mode == WrapMode::Clamp || (mode == WrapMode::Repeat && (n & (n - 1)) == 0);
  };
  return (l.width & (l.width - 1)) == 0 && axis(tex.wrapU, l.width) && axis(tex.wrapV, l.height);
}

// The SIMD samplers' fallback, lane by lane: each active lane's texel quad in its own level;
// the others read texel 0 of level 0 with weights 0.
template <int N>
struct LaneQuads {
  alignas(32) uint32_t t00[N], t10[N], t01[N], t11[N];
  alignas(32) int32_t ax[N], ay[N];
};

template <int N>
inline void FetchLanes(const Texture& tex, const int32_t* level, const float* u, const float* v,
                       int active, LaneQuads<N>& q) {
  for (int i = 0; i < N; ++i) {
    const TexelQuad p = (active & (1 << i)) != 0
                            ? FetchQuad(tex, tex.levels[size_t(level[i])], u[i], v[i])
                            : TexelQuad{tex.levels[0].texels[0],
                                        tex.levels[0].texels[0],
                                        tex.levels[0].texels[0],
                                        tex.levels[0].texels[0],
                                        0,
                                        0};
    q.t00[i] = p.t00;
    q.t10[i] = p.t10;
    q.t01[i] = p.t01;
    q.t11[i] = p.t11;
    q.ax[i] = p.ax;
    q.ay[i] = p.ay;
  }
}

}  // namespace gimbal::detail
