#pragma once
// Where a server's cycles are fused: the seam between the server's protocol (rig_server.h,
// on its loop's thread) and the fusion's work (cycle_fusion.h). The server hands each cycle
// over at its fusion time and passes on the estimates it takes back. InlineFusion, here,
// fuses at once on the loop's thread; FusionThread (rig/os/fusion_thread.h) on a thread of
// its own, handing the same estimates back in the same order, later. The server cannot tell
// which it was given except by when the estimates come.
#include <cstdint>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <vector>

#include "rig/cycle_fusion.h"

namespace trigait::rig {

class FusionRunner {
 public:
  virtual ~FusionRunner() = default;
  /// Hands `cycle` over, with its measurements by sensor index (after every cycle before).
  virtual void Submit(std::int64_t cycle, std::map<int, MeasurementMessage> inputs) = 0;
  /// Appends to `estimates` those of the cycles fused since the last call, in order.
  virtual void TakeEstimates(std::vector<FusedEstimate>& estimates) = 0;
  /// Returns once every cycle handed over is fused.
  virtual void Wait() = 0;
  /// The fusion's counts as of the last cycle fused (at any time).
  virtual FusionCounts counts() const = 0;
  /// The fusion itself: read it only after Wait(), before the next Submit.
  virtual const CycleFusion& fusion() const = 0;
};

/// Moves `from`'s estimates to the end of `to` and empties `from`: by swapping when `to` is
/// empty (no copy; `from` keeps `to`'s old storage for reuse), else one by one.
inline void MoveEstimates(std::vector<FusedEstimate>& from, std::vector<FusedEstimate>& to) {
  if (to.empty()) {
    to.swap(from);
  } else {
    to.insert(to.end(), std::make_move_iterator(from.begin()), std::make_move_iterator(from.end()));
  }
  from.clear();
}

/// Makes the runner of a server's fusion (handed the fusion the server made of its config).
using FusionRunnerFactory =
    std::function<std::unique_ptr<FusionRunner>(std::unique_ptr<CycleFusion> fusion)>;

/// Fuses each cycle as it is handed over, on the caller's thread.
class InlineFusion final : public FusionRunner {
 public:
  explicit InlineFusion(std::unique_ptr<CycleFusion> fusion) : fusion_(std::move(fusion)) {}
  void Submit(std::int64_t cycle, std::map<int, MeasurementMessage> inputs) override {
    fusion_->Fuse(cycle, inputs, done_);
  }
  void TakeEstimates(std::vector<FusedEstimate>& estimates) override {
    MoveEstimates(done_, estimates);
  }
  void Wait() override {}
  FusionCounts counts() const override { return fusion_->counts(); }
  const CycleFusion& fusion() const override { return *fusion_; }

 private:
  std::unique_ptr<CycleFusion> fusion_;
  std::vector<FusedEstimate> done_;
};

}  // namespace trigait::rig
