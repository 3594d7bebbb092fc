#pragma once
// Kinect v2 depth output from a rendered metric depth image: whole millimetres (uint16), 0
// outside the valid range 0.5-4.5 m (libfreenect2 MinDepth/MaxDepth), with the axial noise of
// Fankhauser et al., "Kinect v2 for mobile robot navigation: evaluation and modeling", ICAR 2015:
//   sigma_z(z, theta) = 1.5 - 0.5 z + 0.3 z^2 + 0.1 z^1.5 theta^2 / (pi/2 - theta)^2   [mm]
// with z in metres and theta the angle between the surface normal and the optical axis. theta is
// estimated per pixel from the depth image's gradients (the normal of the two tangents to the
// neighbouring pixels' 3D points, each taken on the side with the smaller depth step, so that a
// silhouette edge does not count as a slanted surface) and capped at max_incidence_deg (the
// model diverges at 90 deg). Noise is Gaussian, independent per pixel and frame. Validity is
// decided on the rendered (true) depth, so a plane at exactly 4.5 m stays valid.
#include <cstdint>
#include <vector>

#include "core/random.h"
#include "core/sensor_frame.h"

namespace trigait::sim {

/// Depth noise switches.
struct DepthNoiseConfig {
  bool enabled = true;              ///< Fankhauser sigma_z(z, theta); off: exact rounding only
  double max_incidence_deg = 80.0;  ///< cap on theta [E] (sigma 36 mm at 3 m)
  double min_range_m = 0.5;         ///< valid range (libfreenect2)
  double max_range_m = 4.5;

  /// An incidence cap of 0-89.9 deg (the model's own clamp), 0.01 m <= min_range_m <
  /// max_range_m <= 65 m (uint16 millimetres).
  core::ConfigProblems Problems() const;
};

/// Fankhauser et al. 2015: axial noise standard deviation in mm at depth `z_m` and incidence
/// angle `theta_rad` (clamped to [0, 89.9 deg]).
double AxialNoiseSigmaMm(double z_m, double theta_rad);

/// The incidence angle (radians) at pixel (u, v) of `depth_m` (metres, row-major, 0 = none),
/// estimated from depth gradients as described above; 0 when no neighbour has depth.
double EstimateIncidenceRad(const std::vector<float>& depth_m, const core::CameraIntrinsics& k,
                            int u_px, int v_px);

/// Converts a rendered depth image (size from `k`) into Kinect output: 0 where the true depth is
/// outside [min_range_m, max_range_m] (or 0), else round(1000 z + noise) mm, at least 1.
/// Throws std::invalid_argument if depth_m's size does not match `k` or the config is bad.
void MakeKinectDepth(const std::vector<float>& depth_m, const core::CameraIntrinsics& k,
                     const DepthNoiseConfig& config, core::Rng& rng, core::DepthImage& out);

}  // namespace trigait::sim
