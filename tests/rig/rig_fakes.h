#pragma once
// Small in-test fakes of the seams for the rig's tests: a world of true time with an event queue
// (manual time advance), per-host clocks with offset and drift, loops on those clocks, a fake
// datagram network with per-link delays and a tamper hook, and a sensor driver that renders
// known world points into synthetic frames (pinhole projection, flat depth patches).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <queue>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/event_loop.h"
#include "core/sensor_driver.h"
#include "core/transport.h"
#include "rig/rig_geometry.h"
#include "rig/wire_format.h"

namespace trigait::rig::testing {

using core::TimeNs;

/// True time and a (time, sequence)-ordered event queue.
class FakeWorld {
 public:
  TimeNs now() const { return now_ns_; }
  std::uint64_t Schedule(TimeNs true_ns, std::function<void()> callback) {
    const std::uint64_t id = ++next_id_;
    queue_.push({std::max(true_ns, now_ns_), id, std::move(callback)});
    live_.insert(id);
    return id;
  }
  /// False if the event already ran, was cancelled, or is unknown.
  bool Cancel(std::uint64_t id) { return live_.erase(id) != 0; }
  /// Runs every event up to and including `true_ns`, then sets the time to it.
  void RunUntil(TimeNs true_ns) {
    while (!queue_.empty() && queue_.top().time_ns <= true_ns) {
      Event event = queue_.top();
      queue_.pop();
      if (live_.erase(event.id) == 0) continue;  // cancelled
      now_ns_ = event.time_ns;
      ++events_run_;
      event.callback();
    }
    now_ns_ = std::max(now_ns_, true_ns);
  }
  void RunFor(TimeNs duration_ns) { RunUntil(now_ns_ + duration_ns); }
  std::uint64_t events_run() const { return events_run_; }
  std::size_t pending() const { return live_.size(); }

 private:
  struct Event {
    TimeNs time_ns;
    std::uint64_t id;
    std::function<void()> callback;
    bool operator<(const Event& other) const {  // min-heap on (time, id)
      return time_ns != other.time_ns ? time_ns > other.time_ns : id > other.id;
    }
  };
  TimeNs now_ns_ = 0;
  std::uint64_t next_id_ = 0;
  std::uint64_t events_run_ = 0;
  std::priority_queue<Event> queue_;
  std::set<std::uint64_t> live_;
};

/// A host clock: host = offset + true + round(true * drift_ppm * 1e-6).
class FakeClock : public core::Clock {
 public:
  FakeClock(const FakeWorld& world, TimeNs offset_ns = 0, double drift_ppm = 0.0)
      : world_(world), offset_ns_(offset_ns), drift_(drift_ppm * 1e-6) {}
  TimeNs NowNs() const override { return HostAt(world_.now()); }
  TimeNs HostAt(TimeNs true_ns) const {
    return offset_ns_ + true_ns + std::llround(static_cast<double>(true_ns) * drift_);
  }
  /// Sets the clock `step_ns` ahead (negative: back), as an administrator would; step_count()
  /// reports it, as the OS does. Timers already armed keep their true times (FakeLoop arms in
  /// true time), as monotonic OS timers do.
  void Step(TimeNs step_ns) {
    offset_ns_ += step_ns;
    ++step_count_;
  }
  std::uint64_t step_count() const override { return step_count_; }
  /// The earliest true time at which this clock reads at least `host_ns`.
  TimeNs TrueAt(TimeNs host_ns) const {
    TimeNs t = std::llround(static_cast<double>(host_ns - offset_ns_) / (1.0 + drift_));
    while (HostAt(t) < host_ns) ++t;
    while (HostAt(t - 1) >= host_ns) --t;
    return t;
  }

 private:
  const FakeWorld& world_;
  TimeNs offset_ns_;
  double drift_;
  std::uint64_t step_count_ = 0;
};

/// An event loop on a host clock: a timer fires at the first true instant the host clock
/// reaches its deadline (plus an optional lateness).
class FakeLoop : public core::EventLoop {
 public:
  FakeLoop(FakeWorld& world, const FakeClock& clock) : world_(world), clock_(clock) {}
  const core::Clock& clock() const override { return clock_; }
  core::TimerId CallAt(TimeNs deadline_ns, std::function<void()> callback) override {
    return world_.Schedule(clock_.TrueAt(deadline_ns) + lateness_ns, std::move(callback));
  }
  bool Cancel(core::TimerId timer_id) override { return world_.Cancel(timer_id); }
  /// Every timer fires this much late (true time).
  TimeNs lateness_ns = 0;

 private:
  FakeWorld& world_;
  const FakeClock& clock_;
};

class FakeTransport;

/// Connects FakeTransports by endpoint. Delay per direction; `tamper` may drop (return false)
/// or modify a datagram in flight.
class FakeNetwork {
 public:
  explicit FakeNetwork(FakeWorld& world) : world_(world) {}
  std::function<TimeNs(const core::Endpoint& from, const core::Endpoint& to)> delay_ns =
      [](const core::Endpoint&, const core::Endpoint&) { return TimeNs{100'000}; };
  std::function<bool(const core::Endpoint& from, const core::Endpoint& to,
                     std::vector<std::uint8_t>& payload)>
      tamper;
  FakeWorld& world() { return world_; }
  std::map<core::Endpoint, FakeTransport*> transports;

 private:
  FakeWorld& world_;
};

class FakeTransport : public core::Transport {
 public:
  FakeTransport(FakeNetwork& network, core::Endpoint endpoint, const FakeClock& clock)
      : network_(network), endpoint_(std::move(endpoint)), clock_(clock) {
    network_.transports[endpoint_] = this;
  }
  ~FakeTransport() override { network_.transports.erase(endpoint_); }

  bool SendTo(const core::Endpoint& destination, std::span<const std::uint8_t> payload) override {
    if (payload.size() > kMaxPayloadBytes || network_.transports.count(destination) == 0) {
      return false;
    }
    ++sent;
    std::vector<std::uint8_t> bytes(payload.begin(), payload.end());
    if (network_.tamper && !network_.tamper(endpoint_, destination, bytes)) return true;
    const TimeNs arrival = network_.world().now() + network_.delay_ns(endpoint_, destination);
    core::Endpoint source = endpoint_;
    FakeNetwork* network = &network_;
    network_.world().Schedule(arrival, [network, source, destination, bytes] {
      auto it = network->transports.find(destination);
      if (it != network->transports.end()) it->second->Deliver(source, bytes);
    });
    return true;
  }
  void SetReceiveHandler(std::function<void(const core::Datagram&)> handler) override {
    handler_ = std::move(handler);
  }
  core::Endpoint local_endpoint() const override { return endpoint_; }

  /// Delivers a datagram now, as if it had just arrived from `source`.
  void Deliver(const core::Endpoint& source, const std::vector<std::uint8_t>& bytes) {
    ++delivered;
    if (!handler_) return;
    core::Datagram datagram{source, bytes, clock_.NowNs()};
    handler_(datagram);
  }
  std::uint64_t sent = 0;
  std::uint64_t delivered = 0;

 private:
  FakeNetwork& network_;
  core::Endpoint endpoint_;
  const FakeClock& clock_;
  std::function<void(const core::Datagram&)> handler_;
};

/// A sensor that sees known world points: 30 Hz frames on the host clock, each joint projected
/// with core::WorldToCamera and the intrinsics, the depth image zero except a flat square of
/// fill_px x fill_px at the joint's depth (rounded to mm) around each joint's pixel.
class FakeSensorDriver : public core::SensorDriver {
 public:
  FakeSensorDriver(core::SensorPlacement placement, const FakeClock& clock,
                   std::vector<std::pair<core::JointId, core::Vec3>> points_W_m)
      : placement_(std::move(placement)), clock_(clock), points_W_m_(std::move(points_W_m)) {}

  const core::CameraIntrinsics& intrinsics() const override { return placement_.intrinsics; }
  std::shared_ptr<const core::SensorFrame> NewestFrameReceivedBy(TimeNs host_time_ns) override {
    ++calls;
    if (!available) return nullptr;
    host_time_ns = std::min(host_time_ns, clock_.NowNs());
    if (host_time_ns < phase_ns) return nullptr;
    const std::int64_t sequence = (host_time_ns - phase_ns) / period_ns;
    return std::make_shared<const core::SensorFrame>(
        MakeFrame(static_cast<std::uint64_t>(sequence), phase_ns + sequence * period_ns));
  }
  std::string Describe() const override { return "fake " + placement_.name; }

  core::SensorFrame MakeFrame(std::uint64_t sequence, TimeNs host_receive_ns) const {
    core::SensorFrame frame;
    frame.sequence = sequence;
    frame.host_receive_time_ns = host_receive_ns;
    frame.device_timestamp_ticks = static_cast<std::uint32_t>(
        static_cast<std::uint64_t>(host_receive_ns / core::kDeviceTickNs));
    const core::CameraIntrinsics& k = placement_.intrinsics;
    frame.depth.width_px = k.width_px;
    frame.depth.height_px = k.height_px;
    frame.depth.depth_mm.assign(static_cast<std::size_t>(k.width_px * k.height_px), 0);
    for (const auto& [joint_id, p_W] : points_W_m_) {
      core::TrackedJoint joint;
      joint.joint = joint_id;
      joint.p_CJ_m = core::WorldToCamera(placement_, p_W);
      if (joint.p_CJ_m.z <= 0.0) {
        frame.joints.push_back(joint);
        continue;
      }
      core::ProjectToPixel(k, joint.p_CJ_m, joint.u_px, joint.v_px);
      joint.state = core::TrackingState::kTracked;
      const int u0 = static_cast<int>(std::lround(joint.u_px));
      const int v0 = static_cast<int>(std::lround(joint.v_px));
      const auto depth_mm = static_cast<std::uint16_t>(std::lround(joint.p_CJ_m.z * 1000.0));
      for (int v = v0 - fill_px / 2; v < v0 - fill_px / 2 + fill_px; ++v) {
        for (int u = u0 - fill_px / 2; u < u0 - fill_px / 2 + fill_px; ++u) {
          if (u < 0 || v < 0 || u >= k.width_px || v >= k.height_px) continue;
          frame.depth.depth_mm[static_cast<std::size_t>(v * k.width_px + u)] = depth_mm;
        }
      }
      frame.joints.push_back(joint);
    }
    return frame;
  }

  bool available = true;
  TimeNs period_ns = 33'333'333;
  TimeNs phase_ns = 7'000'000;
  int fill_px = 30;
  std::uint64_t calls = 0;

 private:
  core::SensorPlacement placement_;
  const FakeClock& clock_;
  std::vector<std::pair<core::JointId, core::Vec3>> points_W_m_;
};

/// The paper-like rig: k1 (0,0,h) and k2 (3,0,h) facing +y, k3 (1.5,4.6,h) facing -y, h = 1 m,
/// points below the sensor plane.
inline RigGeometry PaperLikeGeometry() {
  RigGeometry g;
  // (k1 and k2 turned a little toward the walking area's centre.)
  const auto placement = [](const char* name, core::Vec3 p_WC_m, double yaw_deg) {
    core::SensorPlacement sensor;
    sensor.name = name;
    sensor.p_WC_m = p_WC_m;
    sensor.yaw_deg = yaw_deg;
    return sensor;
  };
  const core::SensorPlacement k1 = placement("k1", {0.0, 0.0, 1.0}, 70.0);
  const core::SensorPlacement k2 = placement("k2", {3.0, 0.0, 1.0}, 110.0);
  const core::SensorPlacement k3 = placement("k3", {1.5, 4.6, 1.0}, -90.0);
  g.sensors = {k1, k2, k3};
  g.point_side = PointSide::kBelowPlane;
  return g;
}

/// Six known joint positions in the middle of the rig, below the sensor plane.
inline std::vector<std::pair<core::JointId, core::Vec3>> KnownJoints() {
  return {{core::JointId::kHipLeft, {1.35, 2.2, 0.92}},
          {core::JointId::kHipRight, {1.62, 2.25, 0.9}},
          {core::JointId::kKneeLeft, {1.33, 2.35, 0.5}},
          {core::JointId::kKneeRight, {1.6, 2.1, 0.52}},
          {core::JointId::kAnkleLeft, {1.3, 2.4, 0.1}},
          {core::JointId::kAnkleRight, {1.63, 2.0, 0.12}}};
}

/// The exact reading a sensor has of a known world point (the ideal measurement).
inline WireJoint ExactReading(const core::SensorPlacement& sensor, core::JointId joint,
                              const core::Vec3& p_W) {
  const core::Vec3 p_C = core::WorldToCamera(sensor, p_W);
  WireJoint w;
  w.joint = joint;
  w.state = core::TrackingState::kTracked;
  w.depth_m = p_C.z;
  w.theta1_rad = std::atan(p_C.x / p_C.z);
  w.theta2_rad = std::atan(-p_C.y / p_C.z);
  return w;
}

inline MeasurementMessage ExactMessage(const RigGeometry& g, int sensor, std::int64_t cycle,
                                       TimeNs capture_ns) {
  MeasurementMessage m;
  m.sensor_index = static_cast<std::uint16_t>(sensor);
  m.cycle = cycle;
  m.capture_time_ns = capture_ns;
  m.send_time_ns = capture_ns;
  for (const auto& [joint, p_W] : KnownJoints()) {
    m.joints.push_back(ExactReading(g.sensors[static_cast<std::size_t>(sensor)], joint, p_W));
  }
  return m;
}

}  // namespace trigait::rig::testing
