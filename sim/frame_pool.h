#pragma once
// Worker threads that make simulated sensors' frames ahead of their clients' requests. A frame
// is a function of its sequence number alone (its pose, render, noise and tracker draws do not
// depend on what was made before, or where), so a frame made on a worker is the frame the
// requesting thread would have made: a run's results do not depend on the number of threads.
// Each worker owns a copy of the world (built from the same scene) and a depth renderer with
// its own OSMesa context.
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "sim/depth_renderer.h"
#include "sim/world.h"

namespace trigait::sim {

/// What a worker makes frames with: its own world and renderer.
struct FrameWorkspace {
  World& world;
  DepthRenderer& renderer;
};

class FramePool {
 public:
  /// A pool of `workers` threads (1-64; std::invalid_argument otherwise), each building its
  /// world from `scene` and a renderer of width x height pixels when the first job comes.
  FramePool(const SceneConfig& scene, int width_px, int height_px, int workers);
  ~FramePool();
  FramePool(const FramePool&) = delete;
  FramePool& operator=(const FramePool&) = delete;

  int workers() const { return workers_; }

  /// Starts the workers now (Submit does at its first call). Throws what World or
  /// DepthRenderer throw (from the first worker that fails).
  void Start();
  /// Runs `job` on the next free worker, in submission order (starting them first).
  void Submit(std::function<void(FrameWorkspace&)> job);
  /// Runs the oldest job not yet started on the calling thread, in `workspace` (its own world
  /// and renderer): a thread waiting for a frame helps. False if there was none.
  bool RunOneHere(FrameWorkspace& workspace);

 private:
  void Work();

  SceneConfig scene_;
  int width_px_ = 0;
  int height_px_ = 0;
  int workers_ = 0;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable started_;
  std::deque<std::function<void(FrameWorkspace&)>> jobs_;
  bool stopping_ = false;
  int workers_started_ = 0;
  std::exception_ptr start_error_;
  std::vector<std::thread> threads_;
};

}  // namespace trigait::sim
