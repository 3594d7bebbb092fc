#include "rig/measurement.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace trigait::rig {

double PatchMeanDepthMm(const core::DepthImage& depth, int u_px, int v_px, int patch_px,
                        int& valid_px) {
  valid_px = 0;
  // An image whose data does not match its size is treated as having no depth.
  if (depth.width_px <= 0 || depth.height_px <= 0 ||
      depth.depth_mm.size() !=
          static_cast<std::size_t>(depth.width_px) * static_cast<std::size_t>(depth.height_px)) {
    return 0.0;
  }
  // The patch [c - side/2, c - side/2 + side - 1], clipped to the image.
  const int half = patch_px / 2;
  const int u0 = std::max(0, u_px - half);
  const int v0 = std::max(0, v_px - half);
  const int u1 = std::min(depth.width_px - 1, u_px - half + patch_px - 1);
  const int v1 = std::min(depth.height_px - 1, v_px - half + patch_px - 1);
  // Sum the non-zero pixels.
  std::uint64_t sum_mm = 0;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const std::uint16_t d = depth.At(u, v);
      if (d != 0) {
        sum_mm += d;
        ++valid_px;
      }
    }
  }
  return valid_px == 0 ? 0.0 : static_cast<double>(sum_mm) / valid_px;
}

double PatchBandMedianDepthMm(const core::DepthImage& depth, int u_px, int v_px, int patch_px,
                              MeasurementConfig::BandReference reference, double reference_mm,
                              double half_width_mm, int& valid_px) {
  valid_px = 0;
  // An image whose data does not match its size, or a band that is not one, has no depth.
  if (depth.width_px <= 0 || depth.height_px <= 0 ||
      depth.depth_mm.size() !=
          static_cast<std::size_t>(depth.width_px) * static_cast<std::size_t>(depth.height_px) ||
      !std::isfinite(half_width_mm) || half_width_mm < 0.0) {
    return 0.0;
  }
  const bool tracker_reference = reference == MeasurementConfig::BandReference::kTrackerDepth;
  if (tracker_reference && !(std::isfinite(reference_mm) && reference_mm > 0.0)) return 0.0;
  // The patch's non-zero depths (the same clipped patch as PatchMeanDepthMm), sorted.
  const int half = patch_px / 2;
  const int u0 = std::max(0, u_px - half);
  const int v0 = std::max(0, v_px - half);
  const int u1 = std::min(depth.width_px - 1, u_px - half + patch_px - 1);
  const int v1 = std::min(depth.height_px - 1, v_px - half + patch_px - 1);
  std::vector<std::uint16_t> depths_mm;
  if (u1 >= u0 && v1 >= v0) {
    depths_mm.reserve(static_cast<std::size_t>(u1 - u0 + 1) *
                      static_cast<std::size_t>(v1 - v0 + 1));
  }
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const std::uint16_t d = depth.At(u, v);
      if (d != 0) depths_mm.push_back(d);
    }
  }
  if (depths_mm.empty()) return 0.0;
  std::sort(depths_mm.begin(), depths_mm.end());
  // The band as a run [first, last) of the sorted depths.
  std::size_t first = 0;
  std::size_t last = 0;
  if (tracker_reference) {
    // [z_t - w, z_t + w].
    const double low_mm = reference_mm - half_width_mm;
    const double high_mm = reference_mm + half_width_mm;
    first =
        static_cast<std::size_t>(std::find_if(depths_mm.begin(), depths_mm.end(),
                                              [low_mm](std::uint16_t d) { return d >= low_mm; }) -
                                 depths_mm.begin());
    last = static_cast<std::size_t>(
        std::find_if(depths_mm.begin() + static_cast<std::ptrdiff_t>(first), depths_mm.end(),
                     [high_mm](std::uint16_t d) { return d > high_mm; }) -
        depths_mm.begin());
  } else {
    // The window [d_i, d_i + 2 w] holding the most depths (two pointers over the sorted run);
    // a later window must hold strictly more, so of equal ones the nearest is kept.
    const double width_mm = 2.0 * half_width_mm;
    std::size_t end = 0;
    for (std::size_t begin = 0; begin < depths_mm.size(); ++begin) {
      end = std::max(end, begin);
      while (end < depths_mm.size() && depths_mm[end] <= depths_mm[begin] + width_mm) ++end;
      if (end - begin > last - first) {
        first = begin;
        last = end;
      }
    }
  }
  if (last <= first) return 0.0;
  // The median of the band's depths (the mean of the middle two for an even count).
  const std::size_t count = last - first;
  valid_px = static_cast<int>(count);
  const std::size_t middle = first + count / 2;
  if (count % 2 == 1) return static_cast<double>(depths_mm[middle]);
  return 0.5 *
         (static_cast<double>(depths_mm[middle - 1]) + static_cast<double>(depths_mm[middle]));
}

double CentreOffsetMmOf(const MeasurementConfig::CentreOffsetMm& offsets, core::JointId joint) {
  switch (joint) {
    case core::JointId::kHipLeft:
    case core::JointId::kHipRight:
      return offsets.hip;
    case core::JointId::kKneeLeft:
    case core::JointId::kKneeRight:
      return offsets.knee;
    case core::JointId::kAnkleLeft:
    case core::JointId::kAnkleRight:
      return offsets.ankle;
    case core::JointId::kTarget:
      return offsets.target;
  }
  return 0.0;
}

core::ConfigProblems MeasurementConfig::Problems() const {
  core::ConfigCheck check;
  check.IntRange("patch_px", patch_px, 1, 512);
  // A band narrower than the depth's 1 mm step would hold one depth value; 2 m is the whole
  // 0.5-4.5 m range about its middle.
  check.Range("band_half_width_mm", band_half_width_mm, 1.0, 2000.0);
  // The centre lies behind the surface (>= 0); 500 mm is more than any body segment's radius.
  check.Range("centre_offset_mm.hip", centre_offset_mm.hip, 0.0, 500.0);
  check.Range("centre_offset_mm.knee", centre_offset_mm.knee, 0.0, 500.0);
  check.Range("centre_offset_mm.ankle", centre_offset_mm.ankle, 0.0, 500.0);
  check.Range("centre_offset_mm.target", centre_offset_mm.target, 0.0, 500.0);
  return check.problems();
}

core::DepthDemand DepthDemandOf(const MeasurementConfig& config) {
  core::DepthDemand demand;
  if (config.depth_source == MeasurementConfig::DepthSource::kTrackerJoint) {
    demand.kind = core::DepthDemand::Kind::kNone;
  } else {
    demand.kind = core::DepthDemand::Kind::kAroundJoints;
    demand.window_px = config.patch_px;
  }
  return demand;
}

std::vector<JointMeasurement> MeasureJoints(const core::SensorFrame& frame,
                                            const core::CameraIntrinsics& k,
                                            const MeasurementConfig& config) {
  // Validate the configuration and the intrinsics.
  core::ThrowIfInvalid("measurement", config.Problems());
  core::ThrowIfInvalid("measurement: intrinsics", k.Problems());

  std::vector<JointMeasurement> result;
  result.reserve(frame.joints.size());
  for (const core::TrackedJoint& joint : frame.joints) {
    JointMeasurement m;
    m.joint = joint.joint;
    m.state = joint.state;
    // The angles need a finite pixel position on (or within half a pixel of) the image (the
    // camera's: a frame whose client reads no pixel carries no image).
    const bool pixel_ok = std::isfinite(joint.u_px) && std::isfinite(joint.v_px) &&
                          joint.u_px > -0.5 && joint.v_px > -0.5 && joint.u_px < k.width_px - 0.5 &&
                          joint.v_px < k.height_px - 0.5;
    if (m.state == core::TrackingState::kNotTracked || !pixel_ok) {
      m.state = core::TrackingState::kNotTracked;
      result.push_back(m);
      continue;
    }
    // theta_1 = atan(x), theta_2 = atan(-y) for the pixel's undistorted normalized
    // coordinates (x, y): (u - cx) / fx and (v - cy) / fy for a pinhole camera, through the
    // lens's inverse otherwise (core::UndistortNormalized).
    double x = 0.0, y = 0.0;
    core::UndistortNormalized(k, (joint.u_px - k.cx_px) / k.fx_px, (joint.v_px - k.cy_px) / k.fy_px,
                              x, y);
    // D: the depth patch's mean, the tracker's z, or the band's median surface depth moved to
    // the centre along the ray: D = D_surface + R / sqrt(1 + x^2 + y^2) (see the header).
    double depth_m = 0.0;
    const int u = static_cast<int>(std::lround(joint.u_px));
    const int v = static_cast<int>(std::lround(joint.v_px));
    switch (config.depth_source) {
      case MeasurementConfig::DepthSource::kDepthPatch:
        depth_m = PatchMeanDepthMm(frame.depth, u, v, config.patch_px, m.patch_valid_px) * 1e-3;
        break;
      case MeasurementConfig::DepthSource::kTrackerJoint:
        depth_m = joint.p_CJ_m.z;
        break;
      case MeasurementConfig::DepthSource::kPatchBandMedian: {
        // R / s: the centre's depth behind the surface on this ray. The tracker's centre z_t
        // puts the surface at z_t - R / s, where the band is centred.
        const double offset_z_mm =
            CentreOffsetMmOf(config.centre_offset_mm, joint.joint) / std::sqrt(1.0 + x * x + y * y);
        const double surface_mm = PatchBandMedianDepthMm(
            frame.depth, u, v, config.patch_px, config.band_reference,
            joint.p_CJ_m.z * 1e3 - offset_z_mm, config.band_half_width_mm, m.patch_valid_px);
        if (surface_mm > 0.0) depth_m = (surface_mm + offset_z_mm) * 1e-3;
        break;
      }
    }
    if (!std::isfinite(depth_m) || depth_m <= 0.0) {
      m.state = core::TrackingState::kNotTracked;
      m.patch_valid_px = 0;
      result.push_back(m);
      continue;
    }
    m.depth_m = depth_m;
    // The tracker's own depth of the joint, whatever D is (0 when it has none).
    m.tracker_depth_m =
        std::isfinite(joint.p_CJ_m.z) && joint.p_CJ_m.z > 0.0 ? joint.p_CJ_m.z : 0.0;
    m.theta1_rad = std::atan(x);
    m.theta2_rad = std::atan(-y);
    result.push_back(m);
  }
  return result;
}

}  // namespace trigait::rig
