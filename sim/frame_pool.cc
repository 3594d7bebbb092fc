#include "sim/frame_pool.h"

#include <stdexcept>

namespace trigait::sim {

FramePool::FramePool(const SceneConfig& scene, int width_px, int height_px, int workers)
    : scene_(scene), width_px_(width_px), height_px_(height_px), workers_(workers) {
  if (workers < 1 || workers > 64) {
    throw std::invalid_argument("frame pool: 1-64 workers, got " + std::to_string(workers));
  }
}

void FramePool::Start() {
  // The workers, each building its world and renderer (tens of ms: not for a run that never
  // hands a frame over, as the render-free mode).
  if (start_error_) std::rethrow_exception(start_error_);  // it failed before
  if (!threads_.empty()) return;
  for (int i = 0; i < workers_; ++i) threads_.emplace_back([this] { Work(); });
  // Every worker has built its world and renderer (or one failed) before the first job.
  std::unique_lock<std::mutex> lock(mutex_);
  started_.wait(lock, [&] { return workers_started_ == workers_ || start_error_; });
  if (start_error_) {
    stopping_ = true;
    lock.unlock();
    wake_.notify_all();
    for (std::thread& thread : threads_) thread.join();
    std::rethrow_exception(start_error_);
  }
}

FramePool::~FramePool() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& thread : threads_) {
    if (thread.joinable()) thread.join();
  }
}

void FramePool::Submit(std::function<void(FrameWorkspace&)> job) {
  Start();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

bool FramePool::RunOneHere(FrameWorkspace& workspace) {
  std::function<void(FrameWorkspace&)> job;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (jobs_.empty()) return false;
    job = std::move(jobs_.front());
    jobs_.pop_front();
  }
  job(workspace);
  return true;
}

void FramePool::Work() {
  // The worker's own world and renderer (the OSMesa context is made current on this thread).
  std::unique_ptr<World> world;
  std::unique_ptr<DepthRenderer> renderer;
  try {
    world = std::make_unique<World>(scene_);
    renderer = std::make_unique<DepthRenderer>(*world, width_px_, height_px_);
  } catch (...) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!start_error_) start_error_ = std::current_exception();
    started_.notify_all();
    return;
  }
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    ++workers_started_;
  }
  started_.notify_all();
  FrameWorkspace workspace{*world, *renderer};
  // Jobs until stopped; a stopping pool drops the jobs not yet started.
  for (;;) {
    std::function<void(FrameWorkspace&)> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
      if (stopping_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job(workspace);
  }
}

}  // namespace trigait::sim
