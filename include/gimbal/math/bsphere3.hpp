// bSphere3: the seed's bounding sphere, with loose and tight constructions and the tests
// collision detection needs.
#pragma once

#include <iterator>
#include <optional>
#include <span>

#include "gimbal/math/hit3.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/ray3.hpp"

namespace gimbal {

struct bSphere3 {
  float radius = 0.0f;
  point3 loc;

  constexpr bSphere3() = default;
  // Radius and centre in either order: the seed's (radius, centre), and (centre, radius) as every
  // other construction here takes the centre first. A float and a point cannot be mistaken for
  // each other, so both orders mean what they say.
  constexpr bSphere3(float r, const point3& center) : radius(r), loc(center) {}
  constexpr bSphere3(const point3& center, float r) : radius(r), loc(center) {}
  // The seed's construction: centred at `center`, radius = distance to the farthest point.
  template <std::input_iterator It>
  bSphere3(const point3& center, It begin, It end) : loc(center) {
    float r2 = 0.0f;
    for (It it = begin; it != end; ++it) {
      const float d2 = DistanceSquared(*it, center);
      r2 = d2 > r2 ? d2 : r2;
    }
    radius = std::sqrt(r2);
  }
  bSphere3(const point3& center, std::span<const point3> points)
      : bSphere3(center, points.begin(), points.end()) {}

  // The smallest enclosing sphere (Welzl's algorithm, move-to-front, in double precision;
  // expected linear time). Empty input gives radius 0 at the origin.
  static bSphere3 Tight(std::span<const point3> points);
  // Ritter's fast approximation: at most about 5% larger than the tight sphere in practice.
  static bSphere3 Ritter(std::span<const point3> points);
  // The smallest sphere enclosing both.
  static bSphere3 Merge(const bSphere3& a, const bSphere3& b);

  // True when the spheres touch or overlap.
  static bool Intersect(const bSphere3& a, const bSphere3& b) {
    const float r = a.radius + b.radius;
    return DistanceSquared(a.loc, b.loc) <= r * r;
  }
  // True when p lies inside or on the sphere, allowing `tolerance` of slack in the radius.
  bool Contains(const point3& p, float tolerance = 0.0f) const {
    const float r = radius + tolerance;
    return DistanceSquared(p, loc) <= r * r;
  }
  bool Contains(const bSphere3& s) const { return Distance(s.loc, loc) + s.radius <= radius; }

  // Nearest t in the ray's range where the ray meets the sphere's surface.
  std::optional<float> IntersectRay(const ray3& r) const;
};

// Binary operations as free functions, GLM's and pbrt's spelling; they forward to the seed's
// static members.
// The smallest sphere enclosing both.
inline bSphere3 Merge(const bSphere3& a, const bSphere3& b) { return bSphere3::Merge(a, b); }
// True when the spheres touch or overlap.
inline bool Intersect(const bSphere3& a, const bSphere3& b) { return bSphere3::Intersect(a, b); }

// Ray queries (hit3.hpp) on the sphere's surface, as bSphere3::IntersectRay finds it: the nearest
// crossing within the ray's range, so a ray starting inside hits where it leaves (its normal then
// points along the ray). A zero direction never hits. IntersectP does the same work without the
// record.
std::optional<hit3> Intersect(const ray3& r, const bSphere3& s);
bool IntersectP(const ray3& r, const bSphere3& s);

}  // namespace gimbal
