#include "core/geometry/rig.h"

namespace hair4d {

std::optional<int> Rig::FindCamera(const std::string& name) const {
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

}  // namespace hair4d
