#pragma once
// The measurement one client takes of each joint (Yang et al., "Measurement"): the depth D, the
// distance from the joint to the sensor's vertical image plane, as the mean of a patch_px x
// patch_px patch of the depth image centred at the joint's depth pixel (zeros = no return are
// excluded; mm -> m), and the angles from the pinhole model at the joint's sub-pixel (u, v):
//   theta_1 = atan((u - cx) / fx)   (horizontal, positive to the image's right),
//   theta_2 = atan(-(v - cy) / fy)  (vertical, positive up).
// With D = z_C this gives back the camera-frame point (D tan theta_1, -D tan theta_2, D).
//
// Beside the paper's D, a robust one (docs/fusion.md, "Better measurements"): the median of the
// patch's pixels within a depth band around the joint (background and occluders rejected), the
// body's surface, moved to the joint's centre by a per-joint-kind offset R along the pixel's
// ray. The surface point and the centre lie on one ray (direction (tan theta_1, -tan theta_2,
// 1) / s, s = sqrt(1 + tan^2 theta_1 + tan^2 theta_2), Eq. 2: r = D s), the centre R farther:
//   r_centre = r_surface + R   =>   D_centre = D_surface + R / s.
// Adding R to D itself would move the range by R s, too far by R (s - 1) off the optical axis.
#include <vector>

#include "core/joint.h"
#include "core/sensor_driver.h"
#include "core/sensor_frame.h"

namespace trigait::rig {

/// How a client measures. Plain configuration, every field defaulted.
struct MeasurementConfig {
  /// Side of the depth patch, pixels (paper: 20). For an even side the patch spans
  /// [c - side/2, c + side/2 - 1] around the centre pixel c = round(u), round(v).
  int patch_px = 20;
  /// Where D comes from: the depth patch's mean (the paper), the tracker's camera-space z of
  /// the joint (the ideal mode: no background pixels, no surface-versus-centre offset), or the
  /// median of the patch's pixels within the depth band (BandReference, band_half_width_mm)
  /// plus the joint kind's centre offset along the ray (centre_offset_mm).
  enum class DepthSource { kDepthPatch, kTrackerJoint, kPatchBandMedian };
  DepthSource depth_source = DepthSource::kDepthPatch;

  /// What the band of kPatchBandMedian is centred on: where the tracker's joint puts the body's
  /// surface, its camera-space z less the joint kind's centre offset on the ray (the band is
  /// [z_t - R / s - w, z_t - R / s + w], s as in the file's comment), or the patch's densest
  /// depth interval of width 2 w (the window [d, d + 2 w] over the sorted non-zero depths
  /// holding the most pixels; of equal windows the nearest), which needs nothing from the
  /// tracker but its pixel. Measured on paper_walk (docs/fusion.md), the densest interval is
  /// often the floor or the other leg: kTrackerDepth is the default.
  enum class BandReference { kTrackerDepth, kDensestCluster };
  BandReference band_reference = BandReference::kTrackerDepth;
  /// w: the band's half width, mm: about three times the tracker's jitter along the ray at
  /// 3.5 m; 100 and 200 mm measured (docs/fusion.md): a narrower band loses more joints to an
  /// empty band, a wider one keeps more of what is not the joint's surface.
  double band_half_width_mm = 150.0;

  /// R per joint kind: how far behind the surface the patch's band median sees the joint's
  /// centre lies along the ray, mm (kPatchBandMedian only; the paper's D and the tracker's z
  /// are not changed). The joints' defaults cancel the band median's mean range error per
  /// kind on paper_walk, seed 1 (R <- R - mean error, iterated until it was within 3 mm, since
  /// R also moves the band; docs/fusion.md); they are near the mannequin's radii (thigh 74.8 mm at
  /// the knee, shank 51.0 mm at the ankle, the pelvis 102-150 mm about the hips; sim/mannequin.cc).
  struct CentreOffsetMm {
    double hip = 125.0;
    double knee = 81.0;
    double ankle = 39.0;
    /// The static board's centre (paper_static): half its 10 mm thickness.
    double target = 5.0;
  };
  CentreOffsetMm centre_offset_mm;

  /// A patch of 1-512 pixels a side, a band of 1-2000 mm, offsets of 0-500 mm.
  core::ConfigProblems Problems() const;
};

/// The centre offset R of `joint`'s kind (hip, knee, ankle, target), millimetres.
double CentreOffsetMmOf(const MeasurementConfig::CentreOffsetMm& offsets, core::JointId joint);

/// What a client reports of one joint.
struct JointMeasurement {
  core::JointId joint = core::JointId::kHipLeft;
  /// The tracker's state, forced to kNotTracked when no valid depth or angle could be taken
  /// (all-zero or empty patch, (u, v) off the image or non-finite, tracker z <= 0).
  core::TrackingState state = core::TrackingState::kNotTracked;
  /// D in metres; 0 when the state is kNotTracked.
  double depth_m = 0.0;
  double theta1_rad = 0.0;
  double theta2_rad = 0.0;
  /// Non-zero pixels that entered the patch mean or the band's median (0 in kTrackerJoint mode
  /// or when invalid).
  int patch_valid_px = 0;
  /// The tracker's camera-space z of the joint (the SDK's CameraSpacePoint.Z), metres, whatever
  /// D is: with the angles it gives the tracker's own 3D joint (multi-view fusion); 0 when the
  /// state is kNotTracked or the tracker has no positive z.
  double tracker_depth_m = 0.0;
};

/// Measures every joint of `frame` (in the frame's joint order; a kNotTracked joint is passed
/// through as kNotTracked). Never produces NaN. Throws std::invalid_argument if the
/// configuration or the intrinsics have Problems().
std::vector<JointMeasurement> MeasureJoints(const core::SensorFrame& frame,
                                            const core::CameraIntrinsics& k,
                                            const MeasurementConfig& config);

/// The pixels MeasureJoints reads of a frame's depth image: none for kTrackerJoint, else the
/// patch around each joint (the driver seam's DepthDemand).
core::DepthDemand DepthDemandOf(const MeasurementConfig& config);

/// The median of the non-zero pixels of the patch (as PatchMeanDepthMm) whose depth lies
/// within [reference - half_width, reference + half_width], millimetres; the reference is
/// `reference_mm` for kTrackerDepth and the densest interval's centre for kDensestCluster
/// (reference_mm unused). For an even count, the mean of the two middle values. `valid_px`
/// receives the pixels in the band. Returns 0 with valid_px = 0 when the band is empty (no
/// valid pixel, an image whose size does not match its data, a reference not finite or <= 0).
double PatchBandMedianDepthMm(const core::DepthImage& depth, int u_px, int v_px, int patch_px,
                              MeasurementConfig::BandReference reference, double reference_mm,
                              double half_width_mm, int& valid_px);

/// The mean of the non-zero pixels of the patch_px x patch_px patch centred at pixel
/// (u_px, v_px), clipped to the image, millimetres; `valid_px` receives the count. Returns 0
/// with valid_px = 0 when no pixel is valid (or the image's size does not match its data).
double PatchMeanDepthMm(const core::DepthImage& depth, int u_px, int v_px, int patch_px,
                        int& valid_px);

}  // namespace trigait::rig
