#include "gimbal/core/version.hpp"

namespace gimbal {
const char* Version() { return GIMBAL_VERSION_STRING; }
}  // namespace gimbal
