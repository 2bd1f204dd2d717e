#include "gimbal/shade/lighting.hpp"

#include <algorithm>
#include <cmath>

namespace gimbal {

namespace {

color3 Rgb(const color4& c) { return {c.r, c.g, c.b}; }

}  // namespace

LightRig LightRig::Prepare(std::span<const Light> worldLights, const color4& globalAmbient,
                           const matrix4& view, const LightingOptions& options) {
  LightRig rig;
  rig.Set(worldLights, globalAmbient, view, options);
  return rig;
}

void LightRig::Set(std::span<const Light> worldLights, const color4& ambient, const matrix4& view,
                   const LightingOptions& lightingOptions) {
  globalAmbient = Rgb(ambient);
  options = lightingOptions;
  lights.clear();
  for (const Light& in : worldLights) {
    PreparedLight p;
    p.type = in.type;
    p.diffuse = Rgb(in.diffuse);
    p.specular = Rgb(in.specular);
    p.ambient = Rgb(in.ambient);
    p.position = TransformPoint(in.position, view);
    const point3 travel = TransformVector(in.direction, view).Normalized();
    p.toLight = -travel;
    p.axis = travel;
    // A range past sqrt(FLT_MAX) would overflow when squared: treat it as unlimited.
    p.rangeSquared = in.range < 1.8e19f ? in.range * in.range : INFINITY;
    p.attenuation0 = in.attenuation0;
    p.attenuation1 = in.attenuation1;
    p.attenuation2 = in.attenuation2;
    p.cosHalfTheta = std::cos(0.5f * in.theta);
    p.cosHalfPhi = std::cos(0.5f * in.phi);
    p.falloff = in.falloff;
    lights.push_back(p);
  }
}

LitColor LightPoint(const LightRig& rig, const SurfaceColors& surface, const point3& position,
                    const point3& normal) {
  color3 ambient = rig.globalAmbient;
  color3 diffuse, specular;
  const bool wantSpecular =
      rig.options.specular && surface.power >= 0.0f &&
      (surface.specular.r > 0.0f || surface.specular.g > 0.0f || surface.specular.b > 0.0f);
  point3 toEye(0.0f, 0.0f, -1.0f);
  if (wantSpecular && rig.options.localViewer) toEye = (-position).Normalized();

  for (const PreparedLight& light : rig.lights) {
    point3 toLight = light.toLight;
    float scale = 1.0f;  // attenuation times spot factor
    if (light.type != LightType::Directional) {
      const point3 delta = light.position - position;
      const float d2 = delta.MagSquared();
      if (d2 > light.rangeSquared) continue;
      const float d = std::sqrt(d2);
      toLight = d > 0.0f ? delta / d : point3(0.0f, 0.0f, 0.0f);
      const float denom = light.attenuation0 + light.attenuation1 * d + light.attenuation2 * d2;
      scale = denom > 0.0f ? 1.0f / denom : 0.0f;
      if (light.type == LightType::Spot) {
        const float rho = -(light.axis * toLight);
        if (rho <= light.cosHalfPhi) {
          scale = 0.0f;
        } else if (rho <= light.cosHalfTheta) {
          const float t = (rho - light.cosHalfPhi) / (light.cosHalfTheta - light.cosHalfPhi);
          scale *= light.falloff == 1.0f ? t : std::pow(t, light.falloff);
        }
      }
    }
    if (scale == 0.0f) continue;
    ambient += light.ambient * scale;
    const float nDotL = normal * toLight;
    if (nDotL <= 0.0f) continue;
    diffuse += light.diffuse * (nDotL * scale);
    if (!wantSpecular) continue;
    const point3 halfway = (toEye + toLight).Normalized();
    const float nDotH = normal * halfway;
    if (nDotH <= 0.0f) continue;
    specular += light.specular * (std::pow(nDotH, surface.power) * scale);
  }

  LitColor out;
  const color3 sum =
      Rgb(surface.emissive) + Rgb(surface.ambient) * ambient + Rgb(surface.diffuse) * diffuse;
  const color3 clamped = sum.Saturated();
  out.diffuse = color4(clamped.r, clamped.g, clamped.b, Saturate(surface.diffuse.a));
  out.specular = wantSpecular ? (Rgb(surface.specular) * specular).Saturated() : color3();
  return out;
}

}  // namespace gimbal
