// gimbal: the foundations of 3D graphics on the CPU. One include for the whole library.
#pragma once

#include "gimbal/core/check.hpp"
#include "gimbal/core/cpu.hpp"
#include "gimbal/core/thread_pool.hpp"
#include "gimbal/core/version.hpp"
#include "gimbal/io/image.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/io/mesh_file.hpp"
#include "gimbal/io/quake3.hpp"
#include "gimbal/io/scene_file.hpp"
#include "gimbal/math/math.hpp"
#include "gimbal/raster/lighting.hpp"
#include "gimbal/raster/renderer.hpp"
#include "gimbal/scene/builtin.hpp"
#include "gimbal/scene/primitives.hpp"
#include "gimbal/scene/scene.hpp"
