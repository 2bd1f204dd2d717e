// The shading models, one strategy each: what a model needs at the vertex, at setup and at the
// fragment is written once, in its file, and the stages take the model as a template parameter
// (WithModel below is the one place that turns RenderOptions::shading into a model):
//   model_flat.hpp      FlatModel      a colour per triangle, lit at setup;
//   model_gouraud.hpp   GouraudModel   the vertices lit in the vertex stage, interpolated;
//   model_phong.hpp     PhongModel     normal and position interpolated, lit per pixel;
//   model_depth.hpp     DepthModel     } debugging views, per pixel
//   model_normals.hpp   NormalsModel   }   (model_per_pixel.hpp: what those three share).
// Every model has:
//   at the vertex  kLitVertices: the vertex stage calls LightVertex on each vertex, which holds
//                  its lit colours from then on;
//   at setup       Face, MakeFace: what the model takes from a whole triangle before clipping;
//                  Record, MakeRecord: what it keeps beside each TriSetup (each Chunk holds an
//                  array of each kind, ModelRecords), from the triangle piece's vertices and
//                  its Face; ReadsVertices: whether that reads the vertices (fetched ahead);
//                  kPrefetchRecord: whether the tiles fetch the record with the triangle;
//   at the fragment Begin: the per-triangle state in the Fragment, from the record; Shade: the
//                  scalar reference colour; with kFourLanes, Shade4 (SSE2) and with kEightLanes
//                  Form8<Model> (model_*_avx2.hpp: the AVX2 shade pass and plain triangles),
//                  which give Shade's bytes, as the tests check.
#pragma once

#include <tuple>
#include <vector>

#include "gimbal/raster/renderer.hpp"
#include "model_depth.hpp"
#include "model_flat.hpp"
#include "model_gouraud.hpp"
#include "model_normals.hpp"
#include "model_phong.hpp"

namespace gimbal::detail {

// A chunk's records: one array for each kind of Record a model keeps.
using ModelRecords = std::tuple<std::vector<FlatModel::Record>, std::vector<GouraudModel::Record>>;

template <class Model>
inline constexpr bool kHasRecord = !std::is_same_v<typename Model::Record, NoRecord>;

// Calls f(Model{}) with the model of `shading`.
template <class F>
void WithModel(Shading shading, F&& f) {
  switch (shading) {
    case Shading::Flat:
      return f(FlatModel{});
    case Shading::Gouraud:
      return f(GouraudModel{});
    case Shading::Phong:
      return f(PhongModel{});
    case Shading::Depth:
      return f(DepthModel{});
    case Shading::Normals:
      return f(NormalsModel{});
  }
}

// Expands X(Model) for every model: the explicit instantiations of the stages.
#define GIMBAL_FOR_EACH_MODEL(X)    \
  X(::gimbal::detail::FlatModel)    \
  X(::gimbal::detail::GouraudModel) \
  X(::gimbal::detail::PhongModel)   \
  X(::gimbal::detail::DepthModel)   \
  X(::gimbal::detail::NormalsModel)

}  // namespace gimbal::detail
