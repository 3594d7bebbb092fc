#include "rig/rig_client.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <variant>

namespace trigait::rig {
namespace {

ClientConfig Validated(ClientConfig config, const core::SensorDriver& driver) {
  core::ThrowIfInvalid("rig client " + config.sensor_name, config.Problems());
  core::ThrowIfInvalid("rig client " + config.sensor_name + ": the driver's intrinsics",
                       driver.intrinsics().Problems());
  return config;
}

}  // namespace

core::ConfigProblems ClientConfig::Problems() const {
  core::ConfigCheck check;
  // Its place in the schedule.
  check.IntRange("client_count", client_count, 1, 1000)
      .IntRange("sensor_index", sensor_index, 0, std::max(client_count - 1, 0));
  // Frame timing and sync bookkeeping.
  check.Range("max_frame_age_ms", max_frame_age_ms, 0.001, 1e6)
      .Range("frame_latency_ms", frame_latency_ms, 0.0, 1000.0)
      .IntRange("max_outstanding_sync", max_outstanding_sync, 1, 1'000'000);
  // The shared parts.
  check.Nested("schedule", schedule.Problems())
      .Nested("sync", sync.Problems())
      .Nested("measurement", measurement.Problems());
  return check.problems();
}

RigClient::RigClient(ClientConfig config, core::EventLoop& loop, core::Transport& transport,
                     core::SensorDriver& driver)
    : config_(Validated(std::move(config), driver)),
      loop_(loop),
      transport_(transport),
      driver_(driver),
      schedule_(config_.schedule, config_.client_count),
      sync_(config_.sync) {
  sync_server_ = config_.sync_server.host.empty() ? config_.server : config_.sync_server;
  poll_interval_s_ = config_.sync.poll_interval_s;
  if (config_.key) auth_.emplace(*config_.key);
  // The driver may leave out the pixels the measurement never reads.
  driver_.SetDepthDemand(DepthDemandOf(config_.measurement));
}

RigClient::~RigClient() {
  if (running_) Stop();
}

void RigClient::Start() {
  if (running_) return;
  running_ = true;
  transport_.SetReceiveHandler([this](const core::Datagram& datagram) { OnDatagram(datagram); });
  // The burst, then the regular polls (SendSyncRequest re-arms itself).
  start_ns_ = loop_.clock().NowNs();
  // Sequences start at the clock's microseconds: above any an earlier process used.
  next_sequence_ = std::max<std::uint64_t>(
      next_sequence_, static_cast<std::uint64_t>(std::max<core::TimeNs>(1, start_ns_ / 1000)));
  clock_steps_seen_ = loop_.clock().step_count();
  burst_remaining_ = config_.sync.burst_count;
  SendSyncRequest();
}

bool RigClient::HandleClockStep() {
  if (loop_.clock().step_count() == clock_steps_seen_) return false;
  clock_steps_seen_ = loop_.clock().step_count();
  ++stats_.clock_steps;
  // Every sample, every outstanding request's T1 and the next slot's host time are on the clock
  // as it was: forget them, and synchronize again at once.
  sync_.Reset();
  restarts_seen_ = sync_.restarts();
  outstanding_.clear();
  if (send_timer_ != 0) loop_.Cancel(send_timer_);
  send_timer_ = 0;
  if (sync_timer_ != 0) loop_.Cancel(sync_timer_);
  sync_timer_ = 0;
  burst_remaining_ = config_.sync.burst_count;
  SendSyncRequest();
  return true;
}

bool RigClient::Send(const core::Endpoint& to, std::span<const std::uint8_t> bytes) {
  if (auth_ && to == config_.server) {
    return transport_.SendTo(
        to, auth_->Seal(bytes, static_cast<std::uint16_t>(config_.sensor_index), next_sequence_++));
  }
  return transport_.SendTo(to, bytes);
}

void RigClient::StartBurst(int count) {
  if (burst_remaining_ > 0 || sync_denied_) return;
  burst_remaining_ = count;
  if (sync_timer_ != 0) loop_.Cancel(sync_timer_);
  sync_timer_ =
      loop_.CallAfter(core::MsToNs(config_.sync.burst_interval_ms), [this] { SendSyncRequest(); });
}

void RigClient::Stop() {
  running_ = false;
  if (sync_timer_ != 0) loop_.Cancel(sync_timer_);
  if (send_timer_ != 0) loop_.Cancel(send_timer_);
  sync_timer_ = 0;
  send_timer_ = 0;
  transport_.SetReceiveHandler([](const core::Datagram&) {});
}

void RigClient::SendSyncRequest() {
  sync_timer_ = 0;
  if (!running_ || sync_denied_) return;
  if (HandleClockStep()) return;  // it sent the request
  // An NTP request (mode 3); T1 is the client clock at send, remembered with the transmit
  // timestamp the answer must echo.
  const core::TimeNs t1 = loop_.clock().NowNs();
  const auto poll_log2_s = static_cast<std::int8_t>(
      std::clamp(std::lround(std::log2(std::max(poll_interval_s_, 1e-3))), -10L, 17L));
  const NtpPacket request = NtpClientRequest(t1, poll_log2_s);
  outstanding_.push_back({request.transmit_timestamp, t1});
  while (outstanding_.size() > static_cast<std::size_t>(config_.max_outstanding_sync)) {
    outstanding_.pop_front();
  }
  ++stats_.sync_requests;
  const auto bytes = EncodeNtp(request);
  if (!Send(sync_server_, bytes)) ++stats_.send_failures;
  // Next request: within the burst, then every poll interval.
  if (burst_remaining_ > 0) --burst_remaining_;
  const core::TimeNs wait_ns = burst_remaining_ > 0 ? core::MsToNs(config_.sync.burst_interval_ms)
                                                    : core::SecondsToNs(poll_interval_s_);
  sync_timer_ = loop_.CallAfter(wait_ns, [this] { SendSyncRequest(); });
}

void RigClient::OnDatagram(const core::Datagram& datagram) {
  if (!running_) return;
  // An answer to a request sent before a step cannot be used (its T1 is on the old clock).
  HandleClockStep();
  // With a key, from the rig's server: its valid seal, a sequence not seen before.
  std::span<const std::uint8_t> payload = datagram.payload;
  if (auth_ && sync_server_ == config_.server) {
    const DatagramAuth::Opened opened = auth_->Open(payload);
    if (!opened.authentic || opened.sender != kServerSenderId) {
      ++stats_.rejected_unauthenticated;
      return;
    }
    if (!server_window_.Accept(opened.sequence)) {
      ++stats_.rejected_replayed;
      return;
    }
    payload = opened.payload;
  }
  // Only NTP answers are expected (from the sync server), and only to requests still
  // outstanding: their origin timestamp is a transmit timestamp this client sent.
  const DecodeResult decoded = Decode(payload);
  const NtpPacket* reply = decoded.ok() ? std::get_if<NtpPacket>(&decoded.message()) : nullptr;
  if (reply == nullptr || CheckNtpReply(*reply) == NtpReplyVerdict::kNotAServer) {
    ++stats_.rejected;
    return;
  }
  const auto match = std::find_if(
      outstanding_.begin(), outstanding_.end(),
      [&](const Outstanding& o) { return o.transmit_timestamp == reply->origin_timestamp; });
  if (match == outstanding_.end()) {
    ++stats_.rejected;
    return;
  }
  const core::TimeNs t1 = match->t1_ns;
  outstanding_.erase(match);
  // A server without time, or a kiss of death: no sample (RATE: poll half as often; DENY,
  // RSTR: stop asking).
  switch (CheckNtpReply(*reply)) {
    case NtpReplyVerdict::kKissOfDeath: {
      ++stats_.sync_kisses;
      const std::string code = NtpKissCode(*reply);
      if (code == "DENY" || code == "RSTR") sync_denied_ = true;
      if (code == "RATE") {
        poll_interval_s_ = std::min(2.0 * poll_interval_s_, 1024.0);
        burst_remaining_ = 0;  // no more of the burst either
      }
      return;
    }
    case NtpReplyVerdict::kUnsynchronized:
      ++stats_.sync_unsynchronized;
      return;
    case NtpReplyVerdict::kNotAServer:
    case NtpReplyVerdict::kUsable:
      break;
  }
  ++stats_.sync_responses;
  // T2, T3 in the era nearest T1; T4 is the datagram's receive time on this host.
  const core::TimeNs t2 = UnixNsFromNtp(reply->receive_timestamp, t1);
  const core::TimeNs t3 = UnixNsFromNtp(reply->transmit_timestamp, t1);
  if (!sync_.AddSample(t1, t2, t3, datagram.receive_time_ns)) {
    ++stats_.sync_samples_rejected;
  }
  // The estimator restarted (a clock stepped): a new burst, so it synchronizes again at once
  // rather than after min_samples polls.
  if (sync_.restarts() != restarts_seen_) {
    restarts_seen_ = sync_.restarts();
    burst_remaining_ = 0;
    StartBurst(config_.sync.burst_count);
  }
  // A step suspected: confirm or clear it within a few burst intervals, not polls (nothing is
  // sent meanwhile).
  if (sync_.step_suspected()) StartBurst(config_.sync.step_after_samples + 1);
  if (!sync_.synchronized()) return;
  if (stats_.time_to_sync_ms < 0.0) {
    stats_.time_to_sync_ms = core::NsToMs(loop_.clock().NowNs() - start_ns_);
  }
  // The estimate moved: re-aim a pending send at the same cycle, or start sending.
  if (send_timer_ != 0) {
    loop_.Cancel(send_timer_);
    const std::int64_t cycle = next_cycle_;
    send_timer_ = loop_.CallAt(sync_.ToHost(schedule_.SlotStart(cycle, config_.sensor_index)),
                               [this, cycle] { OnSendSlot(cycle); });
  } else {
    ScheduleNextSend();
  }
}

void RigClient::ScheduleNextSend() {
  if (!running_ || !sync_.synchronized()) return;
  // The next slot of this client that has not started yet, never a cycle already handled.
  std::int64_t cycle = schedule_.NextCycleForClient(SyncedNowNs(), config_.sensor_index);
  if (has_last_cycle_ && cycle <= last_cycle_) cycle = last_cycle_ + 1;
  next_cycle_ = cycle;
  send_timer_ = loop_.CallAt(sync_.ToHost(schedule_.SlotStart(cycle, config_.sensor_index)),
                             [this, cycle] { OnSendSlot(cycle); });
}

void RigClient::OnSendSlot(std::int64_t cycle) {
  send_timer_ = 0;
  if (!running_) return;
  // This slot is handled (sent or not): the next one scheduled is a later cycle's.
  has_last_cycle_ = true;
  last_cycle_ = cycle;
  // Out of sync (the clock was set, the sync restarted, or a step is suspected): nothing is
  // sent; a restarted sync schedules the next slot once it is synchronized again.
  if (HandleClockStep() || !sync_.synchronized()) {
    ++stats_.sends_withheld;
    return;
  }
  if (sync_.step_suspected()) {
    ++stats_.sends_withheld;
    ScheduleNextSend();
    return;
  }
  const core::TimeNs host_now = loop_.clock().NowNs();
  const core::TimeNs synced_now = sync_.ToSynced(host_now);
  // A timer that fired after the server fused this cycle: nothing useful to send.
  if (synced_now >= schedule_.FusionTime(cycle)) {
    ++stats_.late_skipped;
    ScheduleNextSend();
    return;
  }
  // The newest frame the host had by the capture instant, if fresh enough.
  const core::TimeNs capture_host =
      std::min(host_now, sync_.ToHost(schedule_.CaptureInstant(cycle)));
  const std::shared_ptr<const core::SensorFrame> frame =
      driver_.NewestFrameReceivedBy(capture_host);
  if (!frame ||
      frame->host_receive_time_ns < capture_host - core::MsToNs(config_.max_frame_age_ms)) {
    ++stats_.frames_missing;
    ScheduleNextSend();
    return;
  }
  // A frame goes out once: the next cycle gets the next frame.
  if (has_sent_frame_ && frame->sequence == last_sent_frame_sequence_) {
    ++stats_.frames_repeated;
    ScheduleNextSend();
    return;
  }
  // Measure and send one datagram.
  MeasurementMessage message;
  message.sensor_index = static_cast<std::uint16_t>(config_.sensor_index);
  message.cycle = cycle;
  message.frame_sequence = frame->sequence;
  message.device_timestamp_ticks = frame->device_timestamp_ticks;
  message.capture_time_ns =
      sync_.ToSynced(frame->host_receive_time_ns - core::MsToNs(config_.frame_latency_ms));
  // Each joint once (the wire rejects repeats), at most kWireMaxJoints.
  std::uint32_t seen = 0;
  for (const JointMeasurement& m :
       MeasureJoints(*frame, driver_.intrinsics(), config_.measurement)) {
    const std::uint32_t bit = 1U << static_cast<unsigned>(m.joint);
    if ((seen & bit) != 0 || core::JointFromIndex(static_cast<int>(m.joint)) == std::nullopt) {
      continue;
    }
    seen |= bit;
    if (message.joints.size() >= kWireMaxJoints) break;
    message.joints.push_back(ToWire(m));
  }
  message.send_time_ns = sync_.ToSynced(loop_.clock().NowNs());
  has_sent_frame_ = true;
  last_sent_frame_sequence_ = frame->sequence;
  if (Send(config_.server, Encode(message))) {
    ++stats_.sent;
  } else {
    ++stats_.send_failures;
  }
  ScheduleNextSend();
}

}  // namespace trigait::rig
