#include "core/sensor_frame.h"

#include <algorithm>

namespace trigait::core {

PixelRect PixelRect::Grown(int margin_px, int width_px, int height_px) const {
  if (Empty()) return *this;
  PixelRect grown{std::max(0, u0 - margin_px), std::max(0, v0 - margin_px),
                  std::min(width_px - 1, u1 + margin_px), std::min(height_px - 1, v1 + margin_px)};
  return grown;
}

PixelRect PixelRect::Union(const PixelRect& other) const {
  if (Empty()) return other;
  if (other.Empty()) return *this;
  return {std::min(u0, other.u0), std::min(v0, other.v0), std::max(u1, other.u1),
          std::max(v1, other.v1)};
}

}  // namespace trigait::core
