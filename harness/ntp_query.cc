#include "harness/ntp_query.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <sstream>
#include <stdexcept>

#include "core/config_check.h"
#include "core/os/poll_event_loop.h"
#include "core/os/steady_clock.h"
#include "core/os/udp_transport.h"
#include "rig/clock_sync.h"
#include "rig/ntp.h"

namespace trigait::harness {
namespace {

std::string Fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

}  // namespace

NtpQueryResult QueryNtpServer(const NtpQueryOptions& options) {
  core::ConfigCheck check;
  check.IntRange("count", options.count, 1, 10000)
      .Range("interval_s", options.interval_s, 0.001, 60.0)
      .Range("timeout_s", options.timeout_s, 0.01, 60.0)
      .Range("clock_offset_ms", options.clock_offset_ms, -1e9, 1e9)
      .Range("clock_drift_ppm", options.clock_drift_ppm, -1000.0, 1000.0);
  core::ThrowIfInvalid("ntp query", check.problems());

  // This host's clock in the realtime clock's base (plus what a test injects), a socket.
  core::os::PollEventLoop loop(core::os::SteadyClock::RealtimeAligned(
      std::llround(options.clock_offset_ms * 1e6), options.clock_drift_ppm));
  core::os::UdpTransport transport(loop, {"0.0.0.0", 0});
  rig::ClockSyncEstimator estimator;
  NtpQueryResult result;
  struct Outstanding {
    std::uint64_t transmit_timestamp = 0;
    core::TimeNs t1_ns = 0;
  };
  std::deque<Outstanding> outstanding;
  const core::TimeNs start_ns = loop.clock().NowNs();
  const int poll_log2_s = static_cast<int>(std::lround(std::log2(options.interval_s)));

  // Each answer: matched to a request by its origin timestamp, then judged as a client does.
  transport.SetReceiveHandler([&](const core::Datagram& datagram) {
    const std::optional<rig::NtpPacket> reply = rig::DecodeNtp(datagram.payload);
    if (!reply || rig::CheckNtpReply(*reply) == rig::NtpReplyVerdict::kNotAServer) return;
    const auto match = std::find_if(outstanding.begin(), outstanding.end(), [&](const auto& o) {
      return o.transmit_timestamp == reply->origin_timestamp;
    });
    if (match == outstanding.end()) return;
    const core::TimeNs t1 = match->t1_ns;
    outstanding.erase(match);
    result.stratum = reply->stratum;
    result.leap = reply->leap;
    result.version = reply->version;
    result.poll_log2_s = reply->poll_log2_s;
    result.precision_log2_s = reply->precision_log2_s;
    result.root_delay_ms = 1000.0 * rig::NtpShortSeconds(reply->root_delay);
    result.root_dispersion_ms = 1000.0 * rig::NtpShortSeconds(reply->root_dispersion);
    result.reference_id = rig::NtpReferenceIdText(*reply);
    switch (rig::CheckNtpReply(*reply)) {
      case rig::NtpReplyVerdict::kKissOfDeath:
        ++result.kisses;
        result.kiss_code = rig::NtpKissCode(*reply);
        return;
      case rig::NtpReplyVerdict::kUnsynchronized:
        ++result.unsynchronized;
        return;
      case rig::NtpReplyVerdict::kNotAServer:
      case rig::NtpReplyVerdict::kUsable:
        break;
    }
    // offset = ((t2 - t1) + (t3 - t4)) / 2, delay = (t4 - t1) - (t3 - t2) (RFC 5905).
    const core::TimeNs t2 = rig::UnixNsFromNtp(reply->receive_timestamp, t1);
    const core::TimeNs t3 = rig::UnixNsFromNtp(reply->transmit_timestamp, t1);
    const core::TimeNs t4 = datagram.receive_time_ns;
    NtpQuerySample sample;
    sample.offset_ms = 0.5 * core::NsToMs((t2 - t1) + (t3 - t4));
    sample.delay_ms = core::NsToMs((t4 - t1) - (t3 - t2));
    sample.sent_s = core::NsToSeconds(t1 - start_ns);
    result.samples.push_back(sample);
    ++result.answered;
    estimator.AddSample(t1, t2, t3, t4);
    if (result.sent == options.count && outstanding.empty()) loop.Stop();
  });

  // The requests, interval_s apart; then the wait for the last answers.
  std::function<void()> send = [&] {
    const core::TimeNs t1 = loop.clock().NowNs();
    const rig::NtpPacket request =
        rig::NtpClientRequest(t1, static_cast<std::int8_t>(std::clamp(poll_log2_s, -10, 17)));
    outstanding.push_back({request.transmit_timestamp, t1});
    const auto bytes = rig::EncodeNtp(request);
    transport.SendTo(options.server, bytes);
    ++result.sent;
    if (result.sent < options.count) {
      loop.CallAfter(core::SecondsToNs(options.interval_s), send);
    }
  };
  send();
  const core::TimeNs last_request_ns =
      start_ns + core::SecondsToNs(options.interval_s * (options.count - 1));
  loop.RunUntil(last_request_ns + core::SecondsToNs(options.timeout_s));

  // The minimum-delay sample, and the fit.
  if (!result.samples.empty()) {
    const auto best = std::min_element(
        result.samples.begin(), result.samples.end(),
        [](const NtpQuerySample& a, const NtpQuerySample& b) { return a.delay_ms < b.delay_ms; });
    result.offset_ms = best->offset_ms;
    result.delay_ms = best->delay_ms;
    result.fitted_offset_ms = core::NsToMs(estimator.OffsetAt(loop.clock().NowNs()));
    result.drift_ppm = estimator.drift_ppm();
    result.drift_fitted = result.drift_ppm != 0.0;
  }
  return result;
}

std::string NtpQueryText(const NtpQueryOptions& options, const NtpQueryResult& r) {
  std::ostringstream out;
  out << "ntp query " << options.server.ToString() << ": " << r.answered << " of " << r.sent
      << " answered";
  if (r.unsynchronized > 0) out << ", " << r.unsynchronized << " without time (unsynchronized)";
  if (r.kisses > 0) out << ", " << r.kisses << " kisses of death (" << r.kiss_code << ")";
  out << "\n";
  if (r.answered == 0) return out.str();
  out << "  stratum " << r.stratum << ", reference " << r.reference_id << ", version " << r.version
      << ", leap " << r.leap << ", precision 2^" << r.precision_log2_s << " s, root delay "
      << Fixed(r.root_delay_ms, 3) << " ms, root dispersion " << Fixed(r.root_dispersion_ms, 3)
      << " ms\n";
  out << "  offset " << Fixed(r.offset_ms, 3) << " ms (server minus this host; the minimum-delay "
      << "exchange), delay " << Fixed(r.delay_ms, 3) << " ms\n";
  out << "  fitted offset " << Fixed(r.fitted_offset_ms, 3) << " ms, drift "
      << (r.drift_fitted ? Fixed(r.drift_ppm, 2) + " ppm"
                         : std::string("not fitted (too few "
                                       "samples or too short)"))
      << "\n";
  return out.str();
}

nlohmann::json NtpQueryJson(const NtpQueryOptions& options, const NtpQueryResult& r) {
  nlohmann::json samples = nlohmann::json::array();
  for (const NtpQuerySample& s : r.samples) {
    samples.push_back({{"offset_ms", s.offset_ms}, {"delay_ms", s.delay_ms}, {"sent_s", s.sent_s}});
  }
  nlohmann::json out = {{"server", options.server.ToString()},
                        {"sent", r.sent},
                        {"answered", r.answered},
                        {"unsynchronized", r.unsynchronized},
                        {"kisses", r.kisses},
                        {"offset_ms", r.offset_ms},
                        {"delay_ms", r.delay_ms},
                        {"fitted_offset_ms", r.fitted_offset_ms},
                        {"drift_fitted", r.drift_fitted},
                        {"drift_ppm", r.drift_ppm},
                        {"stratum", r.stratum},
                        {"leap", r.leap},
                        {"version", r.version},
                        {"precision_log2_s", r.precision_log2_s},
                        {"root_delay_ms", r.root_delay_ms},
                        {"root_dispersion_ms", r.root_dispersion_ms},
                        {"reference_id", r.reference_id},
                        {"samples", samples}};
  if (!r.kiss_code.empty()) out["kiss_code"] = r.kiss_code;
  return out;
}

}  // namespace trigait::harness
