// gimbal: the foundations of 3D graphics on the CPU. One include for the whole library.
#pragma once

#include "gimbal/core/check.hpp"
#include "gimbal/core/cpu.hpp"
#include "gimbal/core/version.hpp"
#include "gimbal/math/math.hpp"
