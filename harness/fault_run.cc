#include "harness/fault_run.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <utility>

#include "core/joint.h"
#include "rig/datagram_auth.h"
#include "rig/wire_format.h"

namespace trigait::harness {
namespace {

// Sensor index of `name`, or -1.
int IndexOf(const std::vector<std::string>& names, const std::string& name) {
  const auto found = std::find(names.begin(), names.end(), name);
  return found == names.end() ? -1 : static_cast<int>(found - names.begin());
}

// How long after a fault's end its host's stamps are still watched.
constexpr core::TimeNs kWatchAfterEndNs = 5 * core::kNsPerS;

}  // namespace

FaultMonitor::FaultMonitor(const std::vector<FaultSpec>& faults,
                           std::vector<std::string> sensor_names,
                           std::function<std::int64_t(core::TimeNs)> server_cycle_at_true)
    : faults_(faults),
      sensor_names_(std::move(sensor_names)),
      cycle_at_(std::move(server_cycle_at_true)),
      accepted_during_(faults.size(), 0),
      max_send_error_ms_(faults.size(), 0.0) {}

void FaultMonitor::OnReception(const rig::ReceptionRecord& record, core::TimeNs true_ns) {
  const int sensor = IndexOf(sensor_names_, record.sensor);
  if (sensor < 0 || sensor >= 64) return;
  delivered_[record.sequence] |= std::uint64_t{1} << sensor;
  // The faulted host's measurements: during the fault, and their stamps until after it.
  const double stamp_error_ms =
      std::abs(core::NsToMs(record.receive_time_ns - record.send_time_ns));
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const FaultSpec& fault = faults_[i];
    if (fault.host != record.sensor) continue;
    const core::TimeNs start_ns = core::SecondsToNs(fault.start_s);
    const core::TimeNs end_ns = core::SecondsToNs(fault.end_s);
    if (true_ns >= start_ns && true_ns < end_ns) ++accepted_during_[i];
    if (true_ns >= start_ns && true_ns < end_ns + kWatchAfterEndNs) {
      max_send_error_ms_[i] = std::max(max_send_error_ms_[i], stamp_error_ms);
    }
  }
}

std::vector<FaultRecord> FaultMonitor::Finish(core::TimeNs end_true_ns,
                                              std::int64_t last_fused_cycle,
                                              const netsim::Network& network,
                                              const std::vector<int>& network_fault_index) const {
  const std::uint64_t full = sensor_names_.size() >= 64
                                 ? ~std::uint64_t{0}
                                 : (std::uint64_t{1} << sensor_names_.size()) - 1;
  auto delivered = [&](std::int64_t cycle) {
    const auto found = delivered_.find(cycle);
    return found == delivered_.end() ? std::uint64_t{0} : found->second;
  };
  std::vector<FaultRecord> records;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const FaultSpec& fault = faults_[i];
    FaultRecord record;
    record.kind = FaultKindName(fault.kind);
    record.host = fault.host;
    record.start_s = fault.start_s;
    record.end_s = fault.end_s;
    record.reached = core::SecondsToNs(fault.start_s) < end_true_ns;
    record.accepted_during = accepted_during_[i];
    record.max_send_clock_error_ms = max_send_error_ms_[i];
    if (i < network_fault_index.size() && network_fault_index[i] >= 0) {
      record.has_network = true;
      record.network = network.fault_stats(static_cast<std::size_t>(network_fault_index[i]));
    }
    if (record.reached) {
      // From the cycle it ended in to the first with every sensor; what was missing from the
      // cycle it began in until then.
      const std::int64_t first_cycle = cycle_at_(core::SecondsToNs(fault.start_s));
      const std::int64_t end_cycle =
          cycle_at_(std::min(core::SecondsToNs(fault.end_s), end_true_ns));
      std::int64_t recovered_cycle = -1;
      for (std::int64_t cycle = end_cycle; cycle <= last_fused_cycle; ++cycle) {
        if (delivered(cycle) == full) {
          recovered_cycle = cycle;
          break;
        }
      }
      if (recovered_cycle >= 0) {
        record.recovered_after_cycles = static_cast<int>(recovered_cycle - end_cycle);
      }
      const std::int64_t last = recovered_cycle >= 0 ? recovered_cycle - 1 : last_fused_cycle;
      for (std::int64_t cycle = first_cycle; cycle <= last; ++cycle) {
        const std::uint64_t mask = delivered(cycle);
        if (mask == full) continue;
        ++record.cycles_incomplete;
        std::uint64_t missing = full & ~mask;
        while (missing != 0) {
          missing &= missing - 1;
          ++record.measurements_missing;
        }
      }
    }
    records.push_back(record);
  }
  return records;
}

namespace {

// One attacker datagram: a measurement in `sensor`'s name for the server's next cycles (the
// review's attack: the first datagram per cycle and sensor wins), or an NTP request.
std::vector<std::uint8_t> AttackDatagram(const FaultSpec& fault, int sensor, std::uint64_t count,
                                         const AttackContext& attack) {
  std::vector<std::uint8_t> bytes;
  if (fault.kind == FaultSpec::Kind::kSpoof) {
    const std::int64_t cycle =
        attack.schedule->CycleAt(attack.server_clock->NowNs()) + 1 + static_cast<int>(count % 2);
    rig::MeasurementMessage message;
    message.sensor_index = static_cast<std::uint16_t>(sensor);
    message.cycle = cycle;
    message.capture_time_ns = attack.schedule->CaptureInstant(cycle);
    message.send_time_ns = message.capture_time_ns;
    for (const core::JointId joint : core::kGaitJoints) {
      rig::WireJoint wire;
      wire.joint = joint;
      wire.state = core::TrackingState::kTracked;
      wire.depth_m = 1.0;
      wire.tracker_depth_m = 1.0;
      message.joints.push_back(wire);
    }
    bytes = rig::Encode(message);
  } else {
    const auto ntp = rig::EncodeNtp(rig::NtpClientRequest(attack.server_clock->NowNs(), 0));
    bytes.assign(ntp.begin(), ntp.end());
  }
  return bytes;
}

}  // namespace

std::vector<int> InjectFaults(const Scenario& scenario, netsim::Network& network,
                              const FaultActions& actions, AttackContext& attack) {
  std::vector<int> network_index;
  netsim::Simulator& simulator = network.simulator();
  attack.sent.assign(scenario.faults.size(), 0);
  // The attacker's host and its own key (the rig's key is what it lacks).
  netsim::Host* attacker = nullptr;
  core::Transport* attacker_socket = nullptr;
  for (const FaultSpec& fault : scenario.faults) {
    if (fault.IsAttack() && attacker == nullptr) {
      attacker = &network.AddHost("attacker", netsim::ClockConfig{});
      attacker_socket = &attacker->OpenTransport(0);
    }
  }
  if (scenario.key) {
    rig::RigKey key = *scenario.key;
    key.bytes[0] ^= 0xff;
    attack.attacker_key.emplace(key);
  }
  for (std::size_t index = 0; index < scenario.faults.size(); ++index) {
    const FaultSpec& fault = scenario.faults[index];
    const core::TimeNs start_ns = core::SecondsToNs(fault.start_s);
    const core::TimeNs end_ns = core::SecondsToNs(fault.end_s);
    network_index.push_back(-1);
    if (fault.IsNetworkFault()) {
      network_index.back() = static_cast<int>(network.AddFault(NetworkFaultOf(fault)));
      continue;
    }
    const int sensor = [&] {
      for (std::size_t i = 0; i < scenario.sensors.size(); ++i) {
        if (scenario.sensors[i].placement.name == fault.host) return static_cast<int>(i);
      }
      return -1;
    }();
    netsim::Host* host = network.FindHost(fault.host);
    switch (fault.kind) {
      case FaultSpec::Kind::kClockStep:
        if (host == nullptr) break;
        simulator.ScheduleAt(
            start_ns, [host, step_ns = core::MsToNs(fault.step_ms)] { host->StepClock(step_ns); });
        break;
      case FaultSpec::Kind::kFrequencyJump:
        if (host == nullptr) break;
        simulator.ScheduleAt(start_ns,
                             [host, ppm = fault.drift_ppm] { host->SetClockDriftPpm(ppm); });
        break;
      case FaultSpec::Kind::kClientCrash:
        if (sensor < 0) break;
        simulator.ScheduleAt(start_ns, [&actions, sensor] { actions.crash_client(sensor); });
        simulator.ScheduleAt(end_ns, [&actions, sensor] { actions.restart_client(sensor); });
        break;
      case FaultSpec::Kind::kSpoof:
      case FaultSpec::Kind::kSyncFlood: {
        // Datagrams at rate_hz from start to end, each scheduled by the one before.
        const auto period_ns = std::max<core::TimeNs>(1, std::llround(1e9 / fault.rate_hz));
        auto send = std::make_shared<std::function<void()>>();
        *send = [&simulator, &attack, &fault, sensor, index, end_ns, period_ns, attacker_socket,
                 key = attack.attacker_key ? &*attack.attacker_key : nullptr,
                 send_ref = std::weak_ptr(send)] {
          if (simulator.now_ns() >= end_ns) return;
          // Sealed with the attacker's own key when the rig authenticates.
          std::vector<std::uint8_t> bytes =
              AttackDatagram(fault, sensor, attack.sent[index], attack);
          if (key != nullptr) {
            bytes = key->Seal(bytes, static_cast<std::uint16_t>(std::max(sensor, 0)),
                              attack.sent[index] + 1);
          }
          attacker_socket->SendTo(attack.server, bytes);
          ++attack.sent[index];
          if (const auto self = send_ref.lock()) simulator.ScheduleAfter(period_ns, *self);
        };
        attack.senders.push_back(send);
        simulator.ScheduleAt(start_ns, *send);
        break;
      }
      default:  // sensor_outage: SensorOutages; the network kinds: above
        break;
    }
  }
  return network_index;
}

netsim::LinkFault NetworkFaultOf(const FaultSpec& fault) {
  // The kind netsim models it as (the partition, and what is no network kind: never asked).
  netsim::LinkFault link = fault.link;
  link.kind = [kind = fault.kind] {
    switch (kind) {
      case FaultSpec::Kind::kBurstLoss:
        return netsim::LinkFault::Kind::kBurstLoss;
      case FaultSpec::Kind::kDuplicate:
        return netsim::LinkFault::Kind::kDuplicate;
      case FaultSpec::Kind::kReorder:
        return netsim::LinkFault::Kind::kReorder;
      case FaultSpec::Kind::kBandwidth:
        return netsim::LinkFault::Kind::kBandwidth;
      case FaultSpec::Kind::kTamper:
        return netsim::LinkFault::Kind::kTamper;
      case FaultSpec::Kind::kReplay:
        return netsim::LinkFault::Kind::kReplay;
      default:
        return netsim::LinkFault::Kind::kPartition;
    }
  }();
  link.start_true_ns = core::SecondsToNs(fault.start_s);
  link.end_true_ns = core::SecondsToNs(fault.end_s);
  link.host = fault.host;
  return link;
}

std::vector<std::pair<core::TimeNs, core::TimeNs>> SensorOutages(const Scenario& scenario,
                                                                 const std::string& name) {
  std::vector<std::pair<core::TimeNs, core::TimeNs>> outages;
  for (const FaultSpec& fault : scenario.faults) {
    if (fault.kind == FaultSpec::Kind::kSensorOutage && fault.host == name) {
      outages.emplace_back(core::SecondsToNs(fault.start_s), core::SecondsToNs(fault.end_s));
    }
  }
  return outages;
}

}  // namespace trigait::harness
