#pragma once
// Off-screen depth rendering of the World for the simulated depth cameras: OSMesa (Mesa's
// software GL, llvmpipe) with one GL context per renderer (one shared by the sensors of a thread,
// one per frame worker: sim/frame_pool.h). For speed the renderer
// does not use MuJoCo's mjr_render: it draws the model's geoms itself, depth-only, from
// mjData's geom_xpos/geom_xmat (set by mj_kinematics), as tessellated primitives with legacy GL
// vertex arrays (no colour writes, lighting, textures, shadows or multisampling), and reads the
// depth buffer straight from OSMesa's memory (OSMesaGetDepthBuffer, no glReadPixels).
// Projection: the exact asymmetric pinhole frustum of the sensor's intrinsics (pixel centres at
// integer (u, v), row 0 at the top):
//   left = -n (cx + 0.5) / fx, right = n (W - 0.5 - cx) / fx,
//   top = n (cy + 0.5) / fy, bottom = -n (H - 0.5 - cy) / fy.
// Measured (bench/sim_bench, 2-core VM, llvmpipe): ~620 renders/s of one 512x424 view of the
// walking mannequin; softpipe (GALLIUM_DRIVER=softpipe) ~140/s. The renderer sets
// LP_NUM_THREADS=0 (render in the calling thread) unless it is already set.
// Supported geoms: plane (size 0 = a 200 m square), sphere, capsule, ellipsoid, cylinder, box.
#include <memory>
#include <vector>

#include "core/camera.h"
#include "core/sensor_frame.h"
#include "sim/world.h"

namespace trigait::sim {

/// Depth renderer limits.
struct DepthRendererConfig {
  double near_m = 0.1;     ///< near clipping plane
  double far_m = 12.0;     ///< far clipping plane (beyond: 0)
  int sphere_slices = 16;  ///< tessellation around the axis
  int sphere_stacks = 10;  ///< tessellation pole to pole
};

/// Renders metric depth images of a World. Owns one OSMesa context; not thread-safe (one
/// thread renders; the context is made current on that thread at each Render).
class DepthRenderer {
 public:
  /// Creates the GL context and the image buffers. Throws std::runtime_error if OSMesa/GL
  /// fails, std::invalid_argument for sizes outside 1..4096 or bad clip planes, and
  /// std::runtime_error if the world has a geom type the renderer cannot draw.
  DepthRenderer(const World& world, int width_px, int height_px,
                DepthRendererConfig config = DepthRendererConfig{});
  ~DepthRenderer();
  DepthRenderer(const DepthRenderer&) = delete;
  DepthRenderer& operator=(const DepthRenderer&) = delete;

  /// Renders the world's current pose (World::SetTime first) from `sensor`'s horizontal camera:
  /// depth along the optical axis (z_C) in metres per pixel, row-major, row 0 at the top, 0
  /// where nothing is hit or outside [near, far]. The sensor's intrinsics must have this
  /// renderer's size (else std::invalid_argument). `depth_m` is resized to width * height.
  void Render(World& world, const core::SensorPlacement& sensor, std::vector<float>& depth_m);
  /// The same within `region` alone (cut to the image; a scissor, so the rasterizer works only
  /// there): the pixels of `region` get exactly the values Render gives them, the others of
  /// `depth_m` (resized to width * height if it is not) are left as they were.
  void Render(World& world, const core::SensorPlacement& sensor, std::vector<float>& depth_m,
              const core::PixelRect& region);

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  /// True if the depth buffer is read straight from OSMesa's memory (else glReadPixels).
  bool reads_depth_directly() const;
  /// How many images were rendered.
  std::uint64_t renders() const { return renders_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int width_px_;
  int height_px_;
  DepthRendererConfig config_;
  std::uint64_t renders_ = 0;
};

}  // namespace trigait::sim
