#include "rig/rig_server.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

#include "rig/geometry_check.h"

namespace trigait::rig {

core::ConfigProblems ServerConfig::Problems() const {
  core::ConfigCheck check;
  const std::string geometry_problem = CheckGeometry(geometry);
  check.Require(geometry_problem.empty(), "geometry", geometry_problem)
      .Nested("schedule", schedule.Problems())
      .Nested("multiview", multiview.Problems())
      .Nested("filter", FilterProblems(filter))
      .Range("max_capture_age_ms", max_capture_age_ms, 0.0, 1e6)
      .Range("max_capture_lead_ms", max_capture_lead_ms, 0.0, 1e6)
      .Range("sync_rate_per_s", sync_rate_per_s, 0.001, 1e9)
      .Range("sync_burst", sync_burst, 1.0, 1e9)
      .Range("sync_total_rate_per_s", sync_total_rate_per_s, 1.0, 1e9);
  return check.problems();
}

namespace {

// Takes a token from a bucket refilled at rate_per_s up to burst, if it has one.
bool TakeToken(double& tokens, core::TimeNs& refilled_ns, double rate_per_s, double burst,
               core::TimeNs now_ns) {
  const double elapsed_s = core::NsToSeconds(std::max<core::TimeNs>(0, now_ns - refilled_ns));
  tokens = std::min(burst, tokens + elapsed_s * rate_per_s);
  refilled_ns = std::max(refilled_ns, now_ns);
  if (tokens < 1.0) return false;
  tokens -= 1.0;
  return true;
}

ServerConfig Validated(ServerConfig config) {
  core::ThrowIfInvalid("rig server", config.Problems());
  return config;
}

}  // namespace

RigServer::RigServer(ServerConfig config, core::EventLoop& loop, core::Transport& transport,
                     const FusionRunnerFactory& make_runner)
    : config_(Validated(std::move(config))),
      loop_(loop),
      transport_(transport),
      schedule_(config_.schedule, static_cast<int>(config_.geometry.sensors.size())),
      sensor_state_(config_.geometry.sensors.size()) {
  auto fusion = std::make_unique<CycleFusion>(config_.geometry, config_.multiview, config_.filter);
  runner_ = make_runner ? make_runner(std::move(fusion))
                        : std::make_unique<InlineFusion>(std::move(fusion));
  if (runner_ == nullptr) throw std::invalid_argument("rig server: the fusion runner is null");
  sync_total_bucket_ = {config_.sync_total_rate_per_s, loop_.clock().NowNs()};
  if (config_.key) {
    auth_.emplace(*config_.key);
    next_sequence_ =
        static_cast<std::uint64_t>(std::max<core::TimeNs>(1, loop_.clock().NowNs() / 1000));
  }
}

RigServer::~RigServer() {
  // Detach, but hand nothing on: whatever on_estimate writes to may be gone already (the
  // runner finishes its cycles as it is destroyed; their estimates are dropped).
  if (running_) Detach();
}

std::uint64_t RigServer::rejected_total() const {
  return stats_.rejected_malformed + stats_.rejected_unknown_sensor + stats_.rejected_duplicate +
         stats_.rejected_stale + stats_.rejected_future + stats_.rejected_implausible_time +
         stats_.rejected_unauthenticated + stats_.rejected_replayed;
}

void RigServer::Start() {
  if (running_) return;
  running_ = true;
  transport_.SetReceiveHandler([this](const core::Datagram& datagram) { OnDatagram(datagram); });
  // The first fusion: the next cycle whose fusion time has not passed (and not one fused).
  std::int64_t cycle = schedule_.NextFusionCycle(loop_.clock().NowNs());
  if (has_fused_ && cycle <= last_fused_cycle_) cycle = last_fused_cycle_ + 1;
  ArmFusion(cycle);
}

void RigServer::Stop() {
  Detach();
  Flush();
}

void RigServer::Detach() {
  running_ = false;
  if (fusion_timer_ != 0) loop_.Cancel(fusion_timer_);
  fusion_timer_ = 0;
  transport_.SetReceiveHandler([](const core::Datagram&) {});
}

void RigServer::Flush() {
  runner_->Wait();
  runner_->TakeEstimates(estimates_);
  EmitEstimates();
}

RigServer::Stats RigServer::stats() const {
  // The loop's counts, and the fusion's.
  Stats stats = stats_;
  const FusionCounts fusion = runner_->counts();
  stats.cycles_fused = fusion.cycles_fused;
  stats.fusion_failures = fusion.fusion_failures;
  stats.trilaterations = fusion.trilaterations;
  stats.swaps_repaired = fusion.swaps_repaired;
  return stats;
}

void RigServer::OnDatagram(const core::Datagram& datagram) {
  if (!running_) return;
  ++stats_.received;
  // With a key: a valid seal of a known sensor, a sequence not seen before.
  std::span<const std::uint8_t> payload = datagram.payload;
  std::optional<std::uint16_t> sender;
  if (auth_) {
    const DatagramAuth::Opened opened = auth_->Open(payload);
    if (!opened.authentic || opened.sender >= config_.geometry.sensors.size()) {
      ++stats_.rejected_unauthenticated;
      return;
    }
    if (!replay_windows_[opened.sender].Accept(opened.sequence)) {
      ++stats_.rejected_replayed;
      return;
    }
    sender = opened.sender;
    payload = opened.payload;
  }
  DecodeResult decoded = Decode(payload);
  if (!decoded.ok()) {
    ++stats_.rejected_malformed;
    return;
  }
  // Sync (NTP): answer a client at once with t2 = arrival, t3 = now (server clock = the
  // synchronized clock); any other NTP mode is not for a server.
  if (const auto* request = std::get_if<NtpPacket>(&decoded.message())) {
    AnswerSync(*request, datagram.source, datagram.receive_time_ns);
    return;
  }
  if (auto* measurement = std::get_if<MeasurementMessage>(&std::get<Message>(decoded.value))) {
    // Sealed by one sensor, naming another: spoofed.
    if (sender && measurement->sensor_index != *sender) {
      ++stats_.rejected_unauthenticated;
      return;
    }
    OnMeasurement(std::move(*measurement), datagram.receive_time_ns);
    return;
  }
  ++stats_.rejected_malformed;
}

bool RigServer::SyncAllowed(const core::Endpoint& source, core::TimeNs now_ns) {
  // A token bucket per source, and one over all of them.
  auto found = sync_buckets_.find(source);
  if (found == sync_buckets_.end()) {
    // Bounded: a flood from many (spoofed) sources forgets the table; the total still holds.
    if (sync_buckets_.size() >= 4096) sync_buckets_.clear();
    found = sync_buckets_.emplace(source, SyncBucket{config_.sync_burst, now_ns}).first;
  }
  SyncBucket& bucket = found->second;
  if (!TakeToken(bucket.tokens, bucket.refilled_ns, config_.sync_rate_per_s, config_.sync_burst,
                 now_ns)) {
    return false;
  }
  return TakeToken(sync_total_bucket_.tokens, sync_total_bucket_.refilled_ns,
                   config_.sync_total_rate_per_s, config_.sync_total_rate_per_s, now_ns);
}

void RigServer::AnswerSync(const NtpPacket& request, const core::Endpoint& source,
                           core::TimeNs receive_time_ns) {
  const std::optional<NtpPacket> reply =
      NtpServerReply(request, receive_time_ns, loop_.clock().NowNs(), config_.ntp);
  if (!reply) {
    ++stats_.rejected_malformed;
    return;
  }
  // Without a key anyone may ask: within the source's rate only (no reflector for floods).
  if (!auth_ && !SyncAllowed(source, receive_time_ns)) {
    ++stats_.sync_rate_limited;
    return;
  }
  const auto bytes = EncodeNtp(*reply);
  const bool sent =
      auth_ ? transport_.SendTo(source, auth_->Seal(bytes, kServerSenderId, next_sequence_++))
            : transport_.SendTo(source, bytes);
  if (sent) {
    ++stats_.sync_answered;
  } else {
    ++stats_.send_failures;
  }
}

void RigServer::OnMeasurement(MeasurementMessage&& message, core::TimeNs receive_time_ns) {
  // Validation: known sensor, a cycle still open, not seen before.
  if (message.sensor_index >= config_.geometry.sensors.size()) {
    ++stats_.rejected_unknown_sensor;
    return;
  }
  // Lateness by the arrival (the kernel's receive stamp), not by when the loop got to it.
  const std::int64_t current = schedule_.CycleAt(receive_time_ns);
  if ((has_fused_ && message.cycle <= last_fused_cycle_) || message.cycle < current - 2) {
    ++stats_.rejected_stale;
    return;
  }
  if (message.cycle > current + 2) {
    ++stats_.rejected_future;
    return;
  }
  // A capture time its cycle cannot have (in ns, without overflow: the cycle is near now).
  const core::TimeNs instant_ns = schedule_.CaptureInstant(message.cycle);
  if (message.capture_time_ns < instant_ns - core::MsToNs(config_.max_capture_age_ms) ||
      message.capture_time_ns > instant_ns + core::MsToNs(config_.max_capture_lead_ms)) {
    ++stats_.rejected_implausible_time;
    return;
  }
  auto& cycle_measurements = pending_[message.cycle];
  const int sensor = message.sensor_index;
  if (cycle_measurements.count(sensor) != 0) {
    ++stats_.rejected_duplicate;
    return;
  }
  // Kept for the fusion (moved: the decoded message is the server's); read from there on.
  const MeasurementMessage& kept =
      cycle_measurements.emplace(sensor, std::move(message)).first->second;
  ++stats_.measurements_accepted;
  for (const WireJoint& joint : kept.joints) ++state_counts_[{sensor, joint.joint, joint.state}];

  // The timing record: interval since this sensor's previous datagram vs the design.
  SensorState& state = sensor_state_[static_cast<std::size_t>(sensor)];
  ReceptionRecord record;
  record.sensor = config_.geometry.sensors[static_cast<std::size_t>(sensor)].name;
  record.sequence = kept.cycle;
  record.receive_time_ns = receive_time_ns;
  record.capture_time_ns = kept.capture_time_ns;
  record.send_time_ns = kept.send_time_ns;
  if (state.has_previous) {
    record.has_interval = true;
    record.interval_ms = core::NsToMs(receive_time_ns - state.previous_receive_ns);
    const double designed_ms =
        core::NsToMs(schedule_.cycle_ns() * (kept.cycle - state.previous_cycle));
    record.error_ms = record.interval_ms - designed_ms;
  }
  state.has_previous = true;
  state.previous_cycle = kept.cycle;
  state.previous_receive_ns = receive_time_ns;
  if (on_reception) on_reception(record);
  if (on_measurement) on_measurement(kept);
}

void RigServer::ArmFusion(std::int64_t cycle) {
  fusion_timer_ = loop_.CallAt(schedule_.FusionTime(cycle), [this, cycle] {
    fusion_timer_ = 0;
    if (!running_) return;
    Fuse(cycle);
    ArmFusion(cycle + 1);
  });
}

void RigServer::Fuse(std::int64_t cycle) {
  has_fused_ = true;
  last_fused_cycle_ = cycle;
  // Take this cycle's measurements; drop anything older (it can no longer be fused).
  std::map<int, MeasurementMessage> inputs;
  if (auto it = pending_.find(cycle); it != pending_.end()) inputs = std::move(it->second);
  pending_.erase(pending_.begin(), pending_.upper_bound(cycle));
  stats_.measurements_missing += config_.geometry.sensors.size() - inputs.size();
  // This cycle to the runner, then the estimates of the cycles it has fused so far (this one,
  // inline; earlier ones, from another thread).
  runner_->Submit(cycle, std::move(inputs));
  runner_->TakeEstimates(estimates_);
  EmitEstimates();
}

void RigServer::EmitEstimates() {
  stats_.estimates += estimates_.size();
  if (on_estimate) {
    for (const FusedEstimate& estimate : estimates_) on_estimate(estimate);
  }
  estimates_.clear();
}

}  // namespace trigait::rig
