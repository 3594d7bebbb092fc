#pragma once
// Kinect v2 depth output from a rendered metric depth image: whole millimetres (uint16), 0
// outside the valid range 0.5-4.5 m (libfreenect2 MinDepth/MaxDepth), in three steps:
// 1. Flying pixels: a time-of-flight pixel whose footprint straddles a depth edge integrates
//    the light of both surfaces and reports a depth between them. A pixel with a 4-neighbour
//    more than edge_jump_mm away (the neighbour with the largest step: the other surface) has a
//    share s ~ U(0, max_other_share) [E] of its footprint on that surface; the returned phase is
//    the amplitude-weighted mean of the two (amplitude ~ 1 / z^2, same albedo; for phase
//    differences well under a wrap, the phasor sum's angle is close to this weighted mean) [E]:
//      z_seen = ((1 - s) z / z^2 + s z_o / z_o^2) / ((1 - s) / z^2 + s / z_o^2).
//    The rendered image samples one ray per pixel, so the true coverage is not known: the
//    uniform share stands in for where the edge crosses the footprint [E].
// 2. Axial noise (Fankhauser et al., "Kinect v2 for mobile robot navigation: evaluation and
//    modeling", ICAR 2015):
//      sigma_z(z, theta) = 1.5 - 0.5 z + 0.3 z^2 + 0.1 z^1.5 theta^2 / (pi/2 - theta)^2   [mm]
//    with z in metres and theta the angle between the surface normal and the optical axis,
//    estimated per pixel from the true depth image's gradients (the normal of the two tangents
//    to the neighbouring pixels' 3D points along their own rays, each taken on the side with
//    the smaller depth step, so that a silhouette edge does not count as a slanted surface) and
//    capped at max_incidence_deg (the model diverges at 90 deg). Gaussian, independent per
//    pixel and frame. Validity is decided on the depth before noise (a plane at exactly 4.5 m
//    stays valid; a flying pixel is valid where its mixed depth is in range).
// 3. libfreenect2's edge-aware filter (cpu_depth_packet_processor.cpp, filterPixelStage2, the
//    flying-pixel rule): over the 3x3 neighbourhood (neighbours with depth), with d the centre,
//    min / max the neighbourhood's extremes (the centre included), a pixel becomes 0 when
//      |d - min| > 50 mm and |d - max| > 30 mm and max(|d - min|, |d - max|) > 100 mm
//      and (|d - min| + |d - max|) / 2 > 0 mm and sd(ab) / max(mean(ab), 50) >= 0.05
//    over the nine pixels' amplitude sums ab (0 for a pixel without depth). The amplitude is
//    modelled as ab = ab_sum_at_1m / z^2 [E: amplitude ~ 1/z^2 at a constant albedo]. Pixels on
//    the image's border row and column pass unfiltered, as there. (libfreenect2's first-stage
//    bilateral filter and its phase-based edge count are not modelled.)
#include <cstdint>
#include <vector>

#include "core/random.h"
#include "core/sensor_frame.h"
#include "sim/depth_artifacts.h"
#include "sim/lens_distortion.h"

namespace trigait::sim {

/// Flying pixels at depth edges (step 1 above). Every value [E].
struct FlyingPixelConfig {
  bool enabled = true;
  double edge_jump_mm = 20.0;    ///< a 4-neighbour step larger than this is a depth edge
  double max_other_share = 0.5;  ///< s ~ U(0, this): the other surface's share of the footprint

  /// An edge jump of 1-10000 mm, a share of 0-1.
  core::ConfigProblems Problems() const;
};

/// libfreenect2's flying-pixel filter (step 3 above): its thresholds (libfreenect2's defaults,
/// [V]) and this model's amplitude scale [E].
struct EdgeFilterConfig {
  bool enabled = true;
  double close_delta_mm = 50.0;        ///< edge_close_delta_threshold
  double far_delta_mm = 30.0;          ///< edge_far_delta_threshold
  double max_delta_mm = 100.0;         ///< edge_max_delta_threshold
  double avg_delta_mm = 0.0;           ///< edge_avg_delta_threshold
  double ab_std_dev_threshold = 0.05;  ///< edge_ab_std_dev_threshold
  double ab_avg_min = 50.0;            ///< edge_ab_avg_min_value
  double ab_sum_at_1m = 1200.0;        ///< [E] the amplitude sum of a surface 1 m away

  /// Thresholds of 0-10000 mm, an amplitude threshold of 0-10, amplitudes of 0-1e6.
  core::ConfigProblems Problems() const;
};

/// The depth image's switches.
struct DepthNoiseConfig {
  bool enabled = true;              ///< Fankhauser sigma_z(z, theta); off: exact rounding only
  double max_incidence_deg = 80.0;  ///< cap on theta [E] (sigma 36 mm at 3 m)
  double min_range_m = 0.5;         ///< valid range (libfreenect2)
  double max_range_m = 4.5;
  FlyingPixelConfig flying_pixels;
  EdgeFilterConfig edge_filter;
  /// Optional, off by default (sim/depth_artifacts.h): applied by the simulated sensor, which
  /// knows the feet and the other sensors.
  MultipathConfig multipath;
  InterferenceConfig interference;

  /// An incidence cap of 0-89.9 deg (the model's own clamp), 0.01 m <= min_range_m <
  /// max_range_m <= 65 m (uint16 millimetres), and the parts' own problems.
  core::ConfigProblems Problems() const;
};

/// Fankhauser et al. 2015: axial noise standard deviation in mm at depth `z_m` and incidence
/// angle `theta_rad` (clamped to [0, 89.9 deg]).
double AxialNoiseSigmaMm(double z_m, double theta_rad);

/// The incidence angle (radians) at pixel (u, v) of `depth_m` (metres, row-major, 0 = none),
/// estimated from depth gradients as described above; 0 when no neighbour has depth.
double EstimateIncidenceRad(const std::vector<float>& depth_m, const PixelRays& rays, int u_px,
                            int v_px);

/// Converts a rendered depth image (size from `rays`, the image's pixel rays) into Kinect
/// output, steps 1-3 above: 0 where the depth is outside [min_range_m, max_range_m] (or 0), else
/// round(1000 z + noise) mm, at least 1; then the edge filter. Pixel i's draws are
/// `draws`.Draw(i) (the frame's item of a CounterRng: the noise of a pixel does not depend on
/// which pixels are made). Throws std::invalid_argument if depth_m's size does not match `rays`
/// or the config is bad.
void MakeKinectDepth(const std::vector<float>& depth_m, const PixelRays& rays,
                     const DepthNoiseConfig& config, const core::CounterRng& draws,
                     core::DepthImage& out);

/// The same for the pixels of `windows` alone (out.windows): each gets exactly the value
/// MakeKinectDepth gives it, every other pixel is 0. depth_m must hold the true depth within
/// the windows grown by 2 pixels (the noise reads a pixel's neighbours, the edge filter the
/// neighbours' noisy depths). No window: an empty (0 x 0) image.
void MakeKinectDepthIn(const std::vector<core::PixelRect>& windows,
                       const std::vector<float>& depth_m, const PixelRays& rays,
                       const DepthNoiseConfig& config, const core::CounterRng& draws,
                       core::DepthImage& out);

/// libfreenect2's flying-pixel filter (step 3) on `depth` in place.
void FilterEdgePixels(const EdgeFilterConfig& config, core::DepthImage& depth);
/// The same, deciding the pixels of `regions` alone (their 3x3 neighbourhoods are read).
void FilterEdgePixels(const EdgeFilterConfig& config, core::DepthImage& depth,
                      const std::vector<core::PixelRect>& regions);

}  // namespace trigait::sim
