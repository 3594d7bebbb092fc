#pragma once
// `trigait ntp query HOST:PORT`: measures an NTP server's offset, delay and stratum over a few
// exchanges, as `ntpdate -q` or `chronyd -Q` do, with the rig's own NTP client code (rig/ntp.h)
// and clock-sync estimator (rig/clock_sync.h) over a real UDP socket, on this host's clock
// aligned to the realtime clock (the time NTP servers serve).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/transport.h"

namespace trigait::harness {

struct NtpQueryOptions {
  core::Endpoint server;
  int count = 4;             ///< requests, 1-10000
  double interval_s = 0.25;  ///< between requests, 0.001-60 s
  double timeout_s = 2.0;    ///< waiting for answers after the last request, 0.01-60 s
  /// Injected into this side's clock (the Clock seam, for tests): an offset and a rate error.
  double clock_offset_ms = 0.0;
  double clock_drift_ppm = 0.0;
};

/// One exchange: offset (server minus this host), round-trip delay, milliseconds; when it left.
struct NtpQuerySample {
  double offset_ms = 0.0;
  double delay_ms = 0.0;
  double sent_s = 0.0;  ///< since the first request
};

struct NtpQueryResult {
  int sent = 0;
  int answered = 0;        ///< usable answers (samples)
  int unsynchronized = 0;  ///< answers of a server without time (leap 3, stratum 16+)
  int kisses = 0;          ///< kisses of death
  std::string kiss_code;   ///< the last one's
  std::vector<NtpQuerySample> samples;
  /// The minimum-delay sample's offset and delay (ntpdate's figure); the estimator's fitted
  /// offset now and its drift (server rate over this host's, minus 1) when it could fit one.
  double offset_ms = 0.0;
  double delay_ms = 0.0;
  double fitted_offset_ms = 0.0;
  bool drift_fitted = false;
  double drift_ppm = 0.0;
  /// The last answer's header.
  int stratum = 0;
  int leap = 0;
  int version = 0;
  int poll_log2_s = 0;
  int precision_log2_s = 0;
  double root_delay_ms = 0.0;
  double root_dispersion_ms = 0.0;
  std::string reference_id;
};

/// Runs the exchanges. Throws std::runtime_error for bad options or a socket that cannot be
/// opened; an unanswered server is a result with answered == 0.
NtpQueryResult QueryNtpServer(const NtpQueryOptions& options);

/// The result as lines of text, and as JSON (offset_ms, delay_ms, stratum, samples, ...).
std::string NtpQueryText(const NtpQueryOptions& options, const NtpQueryResult& result);
nlohmann::json NtpQueryJson(const NtpQueryOptions& options, const NtpQueryResult& result);

}  // namespace trigait::harness
