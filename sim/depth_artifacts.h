#pragma once
// Two optional Kinect v2 depth artefacts, off by default, every parameter an engineering choice
// [E] (SENSOR_MODEL.md names them, with no numbers retrieved):
// - Multipath where a foot meets the floor: in the concave corner between a foot and the floor,
//   light that bounced off the other surface comes back late, so the depth reads long. Pixels
//   whose 3D point is within radius_m of an ankle and below height_m above the floor (z = 0)
//   read long by bias_mm (1 - d / radius_m), d the point's distance from the ankle.
// - Interference between Kinects whose views overlap (libfreenect2 #424: "pulls away from the
//   camera" periodically): for each other sensor whose view overlaps this one's, a beat of
//   period_s; during a share `duty` of each period every valid pixel reads long by bias_mm with
//   extra Gaussian noise of extra_noise_mm. The beat's phase is drawn per pair of sensors.
// Both act on the Kinect's uint16 frame, after the noise and the edge filter; only pixels near
// the feet (multipath) or frames in a disturbed phase (interference) are touched.
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/config_check.h"
#include "core/random.h"
#include "core/sensor_frame.h"
#include "core/vec3.h"
#include "sim/lens_distortion.h"

namespace trigait::sim {

struct MultipathConfig {
  bool enabled = false;
  double bias_mm = 20.0;   ///< [E] the extra depth at the ankle's own position
  double radius_m = 0.15;  ///< [E] how far from the ankle the corner reaches
  double height_m = 0.10;  ///< [E] how high above the floor

  /// A bias of 0-1000 mm, a radius of 0.01-2 m, a height of 0-2 m.
  core::ConfigProblems Problems() const;
};

struct InterferenceConfig {
  bool enabled = false;
  double period_s = 2.0;         ///< [E] the beat between two sensors' modulations
  double duty = 0.2;             ///< [E] the disturbed share of each period
  double bias_mm = 15.0;         ///< [E] the pull away from the camera
  double extra_noise_mm = 10.0;  ///< [E] the extra noise's sd

  /// A period of 0.01-1000 s, a duty of 0-1, a bias and noise of 0-1000 mm.
  core::ConfigProblems Problems() const;
};

/// Multipath at the feet: `ankles_W` (world, metres) as seen by `sensor`, whose image `depth`
/// has the pixel rays `rays`.
void AddFootFloorMultipath(const MultipathConfig& config, const std::vector<core::Vec3>& ankles_W,
                           const core::SensorPlacement& sensor, const PixelRays& rays,
                           core::DepthImage& depth);

/// Whether two sensors' views overlap: a point 3 m along either one's optical axis lies in the
/// other's image (in front of it, within 4.5 m).
bool ViewsOverlap(const core::SensorPlacement& a, const core::SensorPlacement& b);

/// The beats of interference on one sensor, from each sensor whose view overlaps its own.
class Interference {
 public:
  /// `phases` in [0, 1): one per interfering sensor (its beat's phase).
  Interference(const InterferenceConfig& config, std::vector<double> phases);
  Interference() = default;

  /// The interfering beats disturbing a frame captured at `t_s` (0 when off).
  int ActiveBeats(double t_s) const;
  /// Applies the disturbance of a frame captured at `t_s` to `depth` (valid pixels only; pixel
  /// i's extra noise is `draws`.Draw(i), so it does not depend on which pixels the frame has).
  void Apply(double t_s, const core::CounterRng& draws, core::DepthImage& depth) const;

 private:
  InterferenceConfig config_;
  std::vector<double> phases_;
};

}  // namespace trigait::sim
