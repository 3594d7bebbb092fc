// Writes the seed corpora of the wire fuzz targets: real datagrams made with rig::Encode and
// rig::EncodeNtp (the readings of the rig tests' exact measurements, tests/rig/rig_fakes.h), a
// few damaged ones, and for server_datagram_fuzz whole exchanges in its record format (see
// server_datagram_fuzz.cc). Run by hand when the wire format changes, then commit the files:
//   build-fuzz/fuzz/make_fuzz_corpus tests/fuzz/corpus
// (scripts/fuzz never writes the checked-in corpus: it fuzzes a scratch copy.)
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "rig/ntp.h"
#include "rig/schedule.h"
#include "rig/wire_format.h"
#include "tests/rig/rig_fakes.h"

namespace {

namespace rig = trigait::rig;
using Bytes = std::vector<std::uint8_t>;
using trigait::core::kNsPerMs;

// A Unix time in 2025, as a client's synchronized clock reads.
constexpr trigait::core::TimeNs k2025Ns = 1'735'689'600'000'000'000;

void WriteFile(const std::filesystem::path& path, const Bytes& bytes) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file.write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  if (!file) {
    std::fprintf(stderr, "make_fuzz_corpus: cannot write %s\n", path.c_str());
    std::exit(1);
  }
}

Bytes Encoded(const rig::Message& message) { return rig::Encode(message); }

// Sensor `sensor`'s exact readings of the rig tests' six joints in `cycle`, with tracker depths
// (the multiview and filtered methods' inputs) when `with_tracker_depth`.
rig::MeasurementMessage Readings(int sensor, std::int64_t cycle, bool with_tracker_depth) {
  const rig::Schedule schedule({}, 3);
  rig::MeasurementMessage m = rig::testing::ExactMessage(rig::testing::PaperLikeGeometry(), sensor,
                                                         cycle, schedule.CaptureInstant(cycle));
  m.frame_sequence = static_cast<std::uint64_t>(cycle);
  m.device_timestamp_ticks = static_cast<std::uint32_t>(cycle * 480);
  m.send_time_ns = schedule.SlotStart(cycle, sensor);
  if (with_tracker_depth) {
    for (rig::WireJoint& joint : m.joints) joint.tracker_depth_m = joint.depth_m;
  }
  return m;
}

rig::NtpPacket ClientRequest(std::uint8_t version) {
  rig::NtpPacket request = rig::NtpClientRequest(k2025Ns, 3);
  request.version = version;
  return request;
}

// A server_datagram_fuzz input: records of (control, u16 length, payload).
class Exchange {
 public:
  // Sends `payload` after `wait_ms` (0-63), with the CRC set and the cycle made relative when
  // asked (the cycle field's low byte then holds the offset from the server's cycle).
  Exchange& Send(int wait_ms, const Bytes& payload, bool set_checksum = true,
                 bool relative_cycle = false) {
    const int control = (wait_ms << 2) | (relative_cycle ? 2 : 0) | (set_checksum ? 1 : 0);
    bytes_.push_back(static_cast<std::uint8_t>(control));
    bytes_.push_back(static_cast<std::uint8_t>(payload.size() & 0xFF));
    bytes_.push_back(static_cast<std::uint8_t>(payload.size() >> 8));
    bytes_.insert(bytes_.end(), payload.begin(), payload.end());
    return *this;
  }
  const Bytes& bytes() const { return bytes_; }

 private:
  Bytes bytes_;
};

// A Measurement whose cycle field is the offset `offset` for a relative-cycle record.
Bytes RelativeReadings(int sensor, std::int8_t offset, bool with_tracker_depth) {
  rig::MeasurementMessage m = Readings(sensor, 0, with_tracker_depth);
  m.cycle = offset;
  return Encoded(m);
}

void WriteWireCorpus(const std::filesystem::path& folder) {
  std::filesystem::create_directories(folder);
  // Measurements: the rig's own, the smallest, one joint, every joint.
  WriteFile(folder / "measurement-k1-6-joints.bin", Encoded(Readings(0, 1, false)));
  WriteFile(folder / "measurement-k3-6-joints-tracker-depth.bin", Encoded(Readings(2, 7, true)));
  rig::MeasurementMessage empty;
  empty.sensor_index = 1;
  empty.cycle = 3;
  WriteFile(folder / "measurement-no-joints.bin", Encoded(empty));
  rig::MeasurementMessage one = Readings(1, 2, true);
  one.joints.resize(1);
  one.joints[0].state = trigait::core::TrackingState::kInferred;
  WriteFile(folder / "measurement-1-joint-inferred.bin", Encoded(one));
  rig::MeasurementMessage all = Readings(0, 4, true);
  rig::WireJoint target = all.joints.back();
  target.joint = trigait::core::JointId::kTarget;
  all.joints.push_back(target);
  WriteFile(folder / "measurement-all-7-joints.bin", Encoded(all));
  // Damaged ones: cut short, a flipped bit in the body, an older version.
  Bytes cut = Encoded(Readings(0, 1, false));
  cut.resize(cut.size() / 2);
  WriteFile(folder / "measurement-truncated.bin", cut);
  Bytes flipped = Encoded(Readings(1, 1, false));
  flipped[20] ^= 0x10;
  WriteFile(folder / "measurement-bad-checksum.bin", flipped);
  Bytes version2 = Encoded(Readings(2, 1, false));
  version2[4] = 2;
  WriteFile(folder / "measurement-version-2.bin", version2);

  // NTP: a client's request (v4, v3), the server's answer, a kiss-o'-death, extension fields.
  const auto ntp = [](const rig::NtpPacket& packet) {
    const auto bytes = rig::EncodeNtp(packet);
    return Bytes(bytes.begin(), bytes.end());
  };
  WriteFile(folder / "ntp-client-request-v4.bin", ntp(ClientRequest(4)));
  WriteFile(folder / "ntp-client-request-v3.bin", ntp(ClientRequest(3)));
  const rig::NtpPacket reply =
      *rig::NtpServerReply(ClientRequest(4), k2025Ns + kNsPerMs, k2025Ns + 2 * kNsPerMs);
  WriteFile(folder / "ntp-server-reply.bin", ntp(reply));
  rig::NtpPacket kiss = reply;
  kiss.stratum = 0;
  kiss.reference_id = 0x52415445;  // "RATE"
  WriteFile(folder / "ntp-kiss-of-death-rate.bin", ntp(kiss));
  Bytes extended = ntp(ClientRequest(4));
  extended.insert(extended.end(), {0x00, 0x02, 0x00, 0x10, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
  WriteFile(folder / "ntp-request-with-extension-field.bin", extended);
}

void WriteServerCorpus(const std::filesystem::path& folder) {
  std::filesystem::create_directories(folder);
  const auto ntp = [](const rig::NtpPacket& packet) {
    const auto bytes = rig::EncodeNtp(packet);
    return Bytes(bytes.begin(), bytes.end());
  };
  // A client's start-up: eight sync requests 20 ms apart.
  Exchange burst;
  for (int i = 0; i < 8; ++i) burst.Send(20, ntp(ClientRequest(4)));
  WriteFile(folder / "sync-burst-8-requests.bin", burst.bytes());

  // One cycle as the schedule has it: a sync request, then k1, k2, k3 in their slots of cycle 1
  // (60, 75, 90 ms), fused at 105 ms.
  Exchange cycle;
  cycle.Send(10, ntp(ClientRequest(4)))
      .Send(50, Encoded(Readings(0, 1, false)))
      .Send(15, Encoded(Readings(1, 1, false)))
      .Send(15, Encoded(Readings(2, 1, false)));
  WriteFile(folder / "one-cycle-3-sensors.bin", cycle.bytes());

  // Four cycles with tracker depths (multiview, the filter), cycles relative to the server's.
  Exchange walk;
  walk.Send(60, ntp(ClientRequest(4)));
  for (int c = 0; c < 4; ++c) {
    walk.Send(c == 0 ? 0 : 30, RelativeReadings(0, 0, true), true, true)
        .Send(15, RelativeReadings(1, 0, true), true, true)
        .Send(15, RelativeReadings(2, 0, true), true, true);
  }
  WriteFile(folder / "four-cycles-tracker-depth-relative.bin", walk.bytes());

  // What the server refuses: a duplicate, a stale and a future cycle, an unknown sensor, a
  // damaged datagram, an NTP answer (not a request), bytes that are no datagram.
  rig::MeasurementMessage unknown = Readings(0, 1, false);
  unknown.sensor_index = 7;
  Bytes damaged = Encoded(Readings(1, 1, false));
  damaged[30] ^= 0x01;
  const rig::NtpPacket reply =
      *rig::NtpServerReply(ClientRequest(4), k2025Ns + kNsPerMs, k2025Ns + 2 * kNsPerMs);
  Exchange refused;
  refused.Send(60, Encoded(Readings(0, 1, false)))
      .Send(1, Encoded(Readings(0, 1, false)))
      .Send(1, RelativeReadings(1, -3, false), true, true)
      .Send(1, RelativeReadings(2, 3, false), true, true)
      .Send(1, Encoded(unknown))
      .Send(1, damaged, false)
      .Send(1, ntp(reply))
      .Send(1, Bytes{'h', 'e', 'l', 'l', 'o'}, false);
  WriteFile(folder / "refused-duplicate-stale-future-unknown-damaged.bin", refused.bytes());

  // Sensors that disagree: k2 reads every joint 0.5 m away, k3 tracks none.
  rig::MeasurementMessage far = Readings(1, 1, true);
  for (rig::WireJoint& joint : far.joints) joint.depth_m = 0.5;
  rig::MeasurementMessage untracked = Readings(2, 1, true);
  for (rig::WireJoint& joint : untracked.joints) {
    joint.state = trigait::core::TrackingState::kNotTracked;
  }
  Exchange disagree;
  disagree.Send(60, Encoded(Readings(0, 1, true)))
      .Send(15, Encoded(far))
      .Send(15, Encoded(untracked));
  WriteFile(folder / "one-cycle-k2-short-ranges-k3-not-tracked.bin", disagree.bytes());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_corpus CORPUS_FOLDER (tests/fuzz/corpus)\n");
    return 2;
  }
  const std::filesystem::path corpus = argv[1];
  WriteWireCorpus(corpus / "wire_decode_fuzz");
  WriteServerCorpus(corpus / "server_datagram_fuzz");
  return 0;
}
