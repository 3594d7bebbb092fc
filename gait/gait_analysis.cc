#include "gait/gait_analysis.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

namespace trigait::gait {
namespace {

using core::Vec3;

Vec3 Pelvis(const GaitSample& s) { return 0.5 * (s.hip_left_W_m + s.hip_right_W_m); }

const Vec3& Ankle(const GaitSample& s, Side side) {
  return side == Side::kLeft ? s.ankle_left_W_m : s.ankle_right_W_m;
}

bool Finite(const GaitSample& s) {
  return std::isfinite(s.time_s) && s.hip_left_W_m.IsFinite() && s.hip_right_W_m.IsFinite() &&
         s.ankle_left_W_m.IsFinite() && s.ankle_right_W_m.IsFinite();
}

// The pelvis's horizontal velocity at sample i: the slope of the least-squares line through
// its positions within +/- window_s (both axes), or none with fewer than 3 samples there.
std::optional<Vec3> PelvisVelocity(const std::vector<GaitSample>& samples, std::size_t i,
                                   double window_s) {
  const double t0 = samples[i].time_s;
  double n = 0, st = 0, stt = 0, sx = 0, sy = 0, stx = 0, sty = 0;
  const auto add = [&](const GaitSample& s) {
    const double t = s.time_s - t0;
    const Vec3 p = Pelvis(s);
    n += 1;
    st += t;
    stt += t * t;
    sx += p.x;
    sy += p.y;
    stx += t * p.x;
    sty += t * p.y;
  };
  for (std::size_t j = i; j-- > 0 && t0 - samples[j].time_s <= window_s;) add(samples[j]);
  for (std::size_t j = i; j < samples.size() && samples[j].time_s - t0 <= window_s; ++j) {
    add(samples[j]);
  }
  const double denominator = n * stt - st * st;
  if (n < 3 || !(denominator > 1e-12)) return std::nullopt;
  return Vec3{(n * stx - st * sx) / denominator, (n * sty - st * sy) / denominator, 0.0};
}

// `samples`' position of `side`'s ankle (or the pelvis) at time t, linearly between samples.
Vec3 At(const std::vector<GaitSample>& samples, double t, const Vec3& (*part)(const GaitSample&)) {
  const auto after =
      std::lower_bound(samples.begin(), samples.end(), t,
                       [](const GaitSample& s, double time) { return s.time_s < time; });
  if (after == samples.begin()) return part(samples.front());
  if (after == samples.end()) return part(samples.back());
  const GaitSample& a = *(after - 1);
  const GaitSample& b = *after;
  const double u = (t - a.time_s) / (b.time_s - a.time_s);
  return part(a) + u * (part(b) - part(a));
}
const Vec3& LeftAnkle(const GaitSample& s) { return s.ankle_left_W_m; }
const Vec3& RightAnkle(const GaitSample& s) { return s.ankle_right_W_m; }
Vec3 AnkleAt(const std::vector<GaitSample>& samples, double t, Side side) {
  return At(samples, t, side == Side::kLeft ? &LeftAnkle : &RightAnkle);
}

// Where a foot stands after a heel strike at t: its mean position over [t, t + window_s], in
// steps of a quarter of the window. Both feet are on the ground then (double support), so the
// mean is of a still foot; it spares the lengths the noise that chose the strike's sample (the
// strike is where the foot is furthest ahead, noise included).
Vec3 AnkleStanding(const std::vector<GaitSample>& samples, double t, Side side, double window_s) {
  Vec3 sum;
  for (int k = 0; k <= 4; ++k) sum = sum + AnkleAt(samples, t + 0.25 * k * window_s, side);
  return 0.2 * sum;
}

// The extremes of one foot's signal (ahead of the pelvis along the pass): maxima are heel
// strikes, minima toe-offs. They are found on the smoothed signal, where an extreme counts once
// the signal has come back by `hysteresis` (noise makes no events); each is then placed on the
// raw signal, at its extreme within two samples, refined by the parabola through it and its
// neighbours (smoothing would pull an asymmetric extreme, such as the slow stance and quick
// swing of a toe-off, toward its slow side). Extremes at the pass's first or last sample are not
// the gait's (the pass cuts them).
std::vector<GaitEvent> Extremes(const std::vector<double>& times, const std::vector<double>& raw,
                                const std::vector<double>& smooth, double hysteresis, Side side) {
  std::vector<GaitEvent> events;
  const std::size_t n = smooth.size();
  if (n < 3) return events;
  const auto record = [&](std::size_t found, bool maximum) {
    // The raw extreme near the smoothed one.
    std::size_t k = found;
    for (std::size_t j = found >= 2 ? found - 2 : 0; j <= std::min(n - 1, found + 2); ++j) {
      if (maximum ? raw[j] > raw[k] : raw[j] < raw[k]) k = j;
    }
    if (k == 0 || k + 1 >= n) return;
    // Vertex of the parabola through (t[k-1], s[k-1]), (t[k], s[k]), (t[k+1], s[k+1]).
    const double t1 = times[k - 1] - times[k], t3 = times[k + 1] - times[k];
    const double s1 = raw[k - 1] - raw[k], s3 = raw[k + 1] - raw[k];
    const double denominator = t1 * t3 * (t1 - t3);
    double offset_s = 0.0;
    if (std::abs(denominator) > 1e-15) {
      const double a = (s1 * t3 - s3 * t1) / denominator;
      const double b = (s3 * t1 * t1 - s1 * t3 * t3) / denominator;
      if (std::abs(a) > 1e-15) offset_s = std::clamp(-b / (2.0 * a), t1, t3);
    }
    events.push_back({times[k] + offset_s, side, maximum});
  };
  // Hysteresis: follow the signal up to a maximum until it falls by `hysteresis`, then down to a
  // minimum until it rises by as much, and so on (the first direction: the first departure).
  int direction = 0;  // +1 following a rise, -1 a fall, 0 not yet known
  std::size_t high = 0, low = 0;
  for (std::size_t k = 1; k < n; ++k) {
    if (smooth[k] > smooth[high]) high = k;
    if (smooth[k] < smooth[low]) low = k;
    if (direction >= 0 && smooth[k] < smooth[high] - hysteresis) {
      if (direction > 0) record(high, true);
      direction = -1;
      low = k;
    } else if (direction <= 0 && smooth[k] > smooth[low] + hysteresis) {
      if (direction < 0) record(low, false);
      direction = 1;
      high = k;
    }
  }
  return events;
}

// The median of `values` (not empty).
double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t m = values.size() / 2;
  return values.size() % 2 == 1 ? values[m] : 0.5 * (values[m - 1] + values[m]);
}

// A pass: samples [first, last] of `samples`.
PassAnalysis AnalyzePass(const std::vector<GaitSample>& all, std::size_t first, std::size_t last,
                         const GaitConfig& config) {
  const std::vector<GaitSample> samples(all.begin() + static_cast<std::ptrdiff_t>(first),
                                        all.begin() + static_cast<std::ptrdiff_t>(last) + 1);
  PassAnalysis pass;
  pass.start_s = samples.front().time_s;
  pass.end_s = samples.back().time_s;
  Vec3 travel = Pelvis(samples.back()) - Pelvis(samples.front());
  travel.z = 0.0;
  pass.direction_W = (1.0 / travel.Norm()) * travel;
  const Vec3& d = pass.direction_W;
  const Vec3 across{-d.y, d.x, 0.0};

  // Each foot's signal, smoothed, and its events.
  std::vector<double> times;
  for (const GaitSample& s : samples) times.push_back(s.time_s);
  for (const Side side : {Side::kLeft, Side::kRight}) {
    std::vector<double> raw;
    for (const GaitSample& s : samples) raw.push_back((Ankle(s, side) - Pelvis(s)).Dot(d));
    // The mean over +/- smoothing_s (a window sliding along the samples).
    std::vector<double> smooth(raw.size());
    std::size_t begin = 0, end = 0;
    double sum = 0.0;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      while (end < raw.size() && times[end] - times[i] <= config.smoothing_s) sum += raw[end++];
      while (times[i] - times[begin] > config.smoothing_s) sum -= raw[begin++];
      smooth[i] = sum / static_cast<double>(end - begin);
    }
    std::vector<double> sorted = smooth;
    std::sort(sorted.begin(), sorted.end());
    const double range = sorted[sorted.size() * 9 / 10] - sorted[sorted.size() / 10];
    const auto events = Extremes(times, raw, smooth, config.hysteresis_share * range, side);
    pass.events.insert(pass.events.end(), events.begin(), events.end());
  }
  std::sort(pass.events.begin(), pass.events.end(),
            [](const GaitEvent& a, const GaitEvent& b) { return a.time_s < b.time_s; });

  // Steps: consecutive heel strikes of the two feet in turn.
  std::vector<GaitEvent> strikes;
  for (const GaitEvent& e : pass.events) {
    if (e.heel_strike) strikes.push_back(e);
  }
  for (std::size_t k = 1; k < strikes.size(); ++k) {
    const GaitEvent& before = strikes[k - 1];
    const GaitEvent& strike = strikes[k];
    if (before.side == strike.side) continue;  // a strike missed between them
    const Vec3 ahead =
        AnkleStanding(samples, strike.time_s, strike.side, config.standing_window_s) -
        AnkleStanding(samples, strike.time_s, before.side, config.standing_window_s);
    pass.steps.push_back({strike.time_s, strike.side, strike.time_s - before.time_s, ahead.Dot(d),
                          std::abs(ahead.Dot(across))});
  }
  // Strides: a foot's consecutive strikes, with its toe-off between them.
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const GaitEvent* previous = nullptr;
    for (const GaitEvent& e : pass.events) {
      if (e.side != side || !e.heel_strike) continue;
      if (previous != nullptr) {
        Stride stride;
        stride.time_s = e.time_s;
        stride.side = side;
        stride.duration_s = e.time_s - previous->time_s;
        stride.length_m = (AnkleStanding(samples, e.time_s, side, config.standing_window_s) -
                           AnkleStanding(samples, previous->time_s, side, config.standing_window_s))
                              .Dot(d);
        int toe_offs = 0;
        double toe_off_s = 0.0;
        for (const GaitEvent& t : pass.events) {
          if (t.side == side && !t.heel_strike && t.time_s > previous->time_s &&
              t.time_s < e.time_s) {
            ++toe_offs;
            toe_off_s = t.time_s;
          }
        }
        if (toe_offs == 1) {
          stride.stance_pct = 100.0 * (toe_off_s - previous->time_s) / stride.duration_s;
        }
        pass.strides.push_back(stride);
      }
      previous = &e;
    }
  }
  return pass;
}

}  // namespace

const char* SideName(Side side) { return side == Side::kLeft ? "left" : "right"; }

std::vector<PassAnalysis> AnalyzePasses(const std::vector<GaitSample>& input,
                                        const GaitConfig& config) {
  std::vector<GaitSample> samples;
  for (const GaitSample& s : input) {
    if (Finite(s) && (samples.empty() || s.time_s > samples.back().time_s)) samples.push_back(s);
  }
  // Walking samples: the pelvis faster than min_speed (with its velocity).
  std::vector<std::optional<Vec3>> velocity(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto v = PelvisVelocity(samples, i, config.velocity_window_s);
    if (v && v->Norm() >= config.min_speed_m_s) velocity[i] = v;
  }
  // Runs of walking samples without gaps, cut where the heading leaves the run's direction.
  std::vector<PassAnalysis> passes;
  const double max_turn_cos = std::cos(config.max_heading_change_deg * std::numbers::pi / 180.0);
  std::size_t i = 0;
  while (i < samples.size()) {
    if (!velocity[i]) {
      ++i;
      continue;
    }
    std::size_t end = i;
    while (end + 1 < samples.size() && velocity[end + 1] &&
           samples[end + 1].time_s - samples[end].time_s <= config.max_gap_s) {
      ++end;
    }
    // The run's direction; it ends early where the velocity turns away from it.
    Vec3 travel = Pelvis(samples[end]) - Pelvis(samples[i]);
    travel.z = 0.0;
    std::size_t last = end;
    if (travel.Norm() > 1e-6) {
      const Vec3 d = (1.0 / travel.Norm()) * travel;
      for (std::size_t k = i; k <= end; ++k) {
        if (velocity[k]->Dot(d) < max_turn_cos * velocity[k]->Norm()) {
          last = k > i ? k - 1 : i;
          break;
        }
      }
      if (samples[last].time_s - samples[i].time_s >= config.min_pass_s) {
        Vec3 pass_travel = Pelvis(samples[last]) - Pelvis(samples[i]);
        pass_travel.z = 0.0;
        if (pass_travel.Norm() > 1e-6) passes.push_back(AnalyzePass(samples, i, last, config));
      }
    }
    i = last + 1;
  }
  return passes;
}

GaitAccumulator::GaitAccumulator(GaitConfig config) : config_(config) {}

void GaitAccumulator::Add(const GaitSample& sample) {
  if (!Finite(sample) || (has_samples_ && sample.time_s <= last_time_s_)) return;
  if (!has_samples_) first_time_s_ = sample.time_s;
  has_samples_ = true;
  last_time_s_ = sample.time_s;
  buffer_.push_back(sample);
  // The newest sample whose velocity window is complete is looked at once: is it a break no
  // pass spans (a gap in the tracks before it, or the pelvis standing still: a turn)?
  const double settled_s = buffer_.back().time_s - config_.velocity_window_s;
  while (next_settled_ < buffer_.size() && buffer_[next_settled_].time_s <= settled_s) {
    const std::size_t k = next_settled_++;
    if (k == 0) continue;
    const auto v = PelvisVelocity(buffer_, k, config_.velocity_window_s);
    if (buffer_[k].time_s - buffer_[k - 1].time_s > config_.max_gap_s || !v ||
        v->Norm() < config_.min_speed_m_s) {
      latest_break_ = k;
    }
  }
  // Every 30 s of buffer, analyse up to the latest break, keeping the rest; past max_buffer_s,
  // everything (a pass cut in two).
  const double buffered_s = buffer_.back().time_s - buffer_.front().time_s;
  if (buffered_s < 30.0) return;
  if (latest_break_ > 0) {
    AnalyzeBuffered(latest_break_);
  } else if (buffered_s > config_.max_buffer_s) {
    AnalyzeBuffered(buffer_.size());
  }
}

void GaitAccumulator::Finish() { AnalyzeBuffered(buffer_.size()); }

void GaitAccumulator::AnalyzeBuffered(std::size_t end) {
  const std::vector<GaitSample> part(buffer_.begin(),
                                     buffer_.begin() + static_cast<std::ptrdiff_t>(end));
  for (const PassAnalysis& pass : AnalyzePasses(part, config_)) Fold(pass);
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(end));
  next_settled_ = next_settled_ > end ? next_settled_ - end : 0;
  latest_break_ = 0;
}

void GaitAccumulator::Fold(const PassAnalysis& pass) {
  ++passes_;
  pass_time_s_ += pass.end_s - pass.start_s;
  for (const GaitEvent& e : pass.events) ++(e.heel_strike ? heel_strikes_ : toe_offs_);
  steps_.insert(steps_.end(), pass.steps.begin(), pass.steps.end());
  strides_.insert(strides_.end(), pass.strides.begin(), pass.strides.end());
}

GaitSummary GaitAccumulator::summary() const {
  GaitSummary summary;
  summary.passes = passes_;
  summary.turns_excluded = std::max<std::int64_t>(0, passes_ - 1);
  summary.excluded_s =
      has_samples_ ? std::max(0.0, last_time_s_ - first_time_s_ - pass_time_s_) : 0.0;
  summary.heel_strikes = heel_strikes_;
  summary.toe_offs = toe_offs_;

  // A step or stride far from the session's median time spans a missed event or holds one
  // that noise (or a left/right swap of the tracks) made: not counted.
  const auto typical = [](const auto& items) {
    std::vector<std::remove_cvref_t<decltype(items.front())>> kept;
    if (items.empty()) return kept;
    std::vector<double> durations;
    for (const auto& item : items) durations.push_back(item.duration_s);
    const double median = Median(durations);
    for (const auto& item : items) {
      if (item.duration_s >= 0.6 * median && item.duration_s <= 1.6 * median) kept.push_back(item);
    }
    return kept;
  };
  const auto mean = [](const std::vector<double>& values) {
    if (values.empty()) return std::optional<double>();
    double sum = 0.0;
    for (const double v : values) sum += v;
    return std::optional<double>(sum / static_cast<double>(values.size()));
  };
  const std::vector<Step> steps = typical(steps_);
  const std::vector<Stride> strides = typical(strides_);
  summary.steps = static_cast<std::int64_t>(steps.size());
  summary.strides = static_cast<std::int64_t>(strides.size());

  std::vector<double> step_time, step_length, step_width, stride_length, speed, stance;
  std::array<std::vector<double>, 2> side_step_time, side_step_length, side_stride_length,
      side_stance;
  for (const Step& step : steps) {
    const auto s = static_cast<std::size_t>(step.side);
    step_time.push_back(step.duration_s);
    step_length.push_back(step.length_m);
    step_width.push_back(step.width_m);
    side_step_time[s].push_back(step.duration_s);
    side_step_length[s].push_back(step.length_m);
  }
  for (const Stride& stride : strides) {
    const auto s = static_cast<std::size_t>(stride.side);
    stride_length.push_back(stride.length_m);
    speed.push_back(stride.length_m / stride.duration_s);
    side_stride_length[s].push_back(stride.length_m);
    if (stride.stance_pct) {
      stance.push_back(*stride.stance_pct);
      side_stance[s].push_back(*stride.stance_pct);
    }
  }
  if (const auto step_s = mean(step_time); step_s && *step_s > 0.0) {
    summary.cadence_steps_per_min = 60.0 / *step_s;
  }
  summary.step_length_m = mean(step_length);
  summary.stride_length_m = mean(stride_length);
  summary.step_width_m = mean(step_width);
  summary.speed_m_s = mean(speed);
  summary.stance_pct = mean(stance);
  if (summary.stance_pct) summary.swing_pct = 100.0 - *summary.stance_pct;
  for (std::size_t s = 0; s < 2; ++s) {
    SideSummary& side = summary.per_side[s];
    side.steps = static_cast<std::int64_t>(side_step_length[s].size());
    side.strides = static_cast<std::int64_t>(side_stride_length[s].size());
    side.step_length_m = mean(side_step_length[s]);
    side.step_time_s = mean(side_step_time[s]);
    side.stride_length_m = mean(side_stride_length[s]);
    side.stance_pct = mean(side_stance[s]);
    if (side.stance_pct) side.swing_pct = 100.0 - *side.stance_pct;
  }
  return summary;
}

}  // namespace trigait::gait
