#include "core/sensor_frame.h"

namespace trigait::core {

ConfigProblems CameraIntrinsics::Problems() const {
  // Sizes one renderer can draw, focal lengths the pinhole model can divide by, and a principal
  // point on the image.
  ConfigCheck check;
  check.IntRange("width_px", width_px, 16, 4096)
      .IntRange("height_px", height_px, 16, 4096)
      .Range("fx_px", fx_px, 1.0, 1e5)
      .Range("fy_px", fy_px, 1.0, 1e5)
      .Range("cx_px", cx_px, 0.0, static_cast<double>(width_px))
      .Range("cy_px", cy_px, 0.0, static_cast<double>(height_px));
  return check.problems();
}

}  // namespace trigait::core
