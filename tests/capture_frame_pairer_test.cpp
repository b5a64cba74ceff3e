// FramePairer on synthetic timestamp streams: jitter, constant skew, drops on either side,
// bursty arrival order.
#include "capture/frame_pairer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "util/error.h"

namespace facecap {
namespace {

constexpr std::int64_t kPeriodNs = 33'333'333;
constexpr double kSkewTolNs = 0.5e6;  // tolerance on the measured mean skew (> 3 sigma)

CameraFrame FrameAt(std::int64_t t, std::uint64_t k) {
  CameraFrame f;
  f.timestamp_ns = t;
  f.sequence = k;  // the true frame index, so pairs can be checked
  return f;
}

struct Streams {
  std::vector<CameraFrame> left, right;
  std::set<std::uint64_t> left_dropped, right_dropped;
};

Streams MakeStreams(int n, std::int64_t skew_ns, std::int64_t jitter_ns, double drop_p, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::int64_t> jitter(-jitter_ns, jitter_ns);
  std::bernoulli_distribution drop(drop_p);
  Streams s;
  for (int k = 0; k < n; ++k) {
    const std::int64_t t = 1'000'000'000LL + k * kPeriodNs;
    if (drop(rng)) {
      s.left_dropped.insert(k);
    } else {
      s.left.push_back(FrameAt(t + jitter(rng), k));
    }
    if (drop(rng)) {
      s.right_dropped.insert(k);
    } else {
      s.right.push_back(FrameAt(t + skew_ns + jitter(rng), k));
    }
  }
  return s;
}

std::vector<StereoFrame> Drain(FramePairer& p) {
  std::vector<StereoFrame> out;
  while (auto f = p.Pop()) out.push_back(std::move(*f));
  return out;
}

FramePairer::Options Opts() {
  FramePairer::Options o;
  o.period_ns = kPeriodNs;
  return o;
}

TEST(FramePairer, PairsInterleavedStreamsWithJitterAndSkew) {
  const Streams s = MakeStreams(300, 2'000'000, 3'000'000, 0.0, 7);
  FramePairer p(Opts());
  std::vector<StereoFrame> pairs;
  for (std::size_t i = 0; i < s.left.size(); ++i) {
    p.Push(CameraSide::kLeft, s.left[i]);
    p.Push(CameraSide::kRight, s.right[i]);
    for (auto& f : Drain(p)) pairs.push_back(std::move(f));
  }
  ASSERT_EQ(pairs.size(), 300u);
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ(pairs[i].left.sequence, pairs[i].right.sequence);
    EXPECT_EQ(pairs[i].sequence, i);
  }
  EXPECT_EQ(p.stats().unpaired_left, 0u);
  EXPECT_EQ(p.stats().unpaired_right, 0u);
  EXPECT_NEAR(p.stats().mean_skew_ns, 2e6, kSkewTolNs);
  EXPECT_LE(p.stats().max_abs_skew_ns, 2'000'000 + 2 * 3'000'000);
}

TEST(FramePairer, DropsOnBothSidesLeaveOnlyTruePairs) {
  const Streams s = MakeStreams(2000, -4'000'000, 2'000'000, 0.05, 11);
  FramePairer p(Opts());
  // Arrival as from two capture threads: each frame reaches the pairer up to 4 periods after
  // it was taken, in order per camera, so one camera is often several frames ahead.
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::int64_t> latency(0, 4 * kPeriodNs);
  struct Arrival {
    std::int64_t at;
    CameraSide side;
    const CameraFrame* frame;
  };
  std::vector<Arrival> arrivals;
  for (const auto* stream : {&s.left, &s.right}) {
    std::int64_t last = 0;
    for (const auto& f : *stream) {
      last = std::max(last, f.timestamp_ns + latency(rng));
      arrivals.push_back({last, stream == &s.left ? CameraSide::kLeft : CameraSide::kRight, &f});
    }
  }
  std::stable_sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) { return a.at < b.at; });
  std::vector<StereoFrame> pairs;
  for (const auto& a : arrivals) {
    p.Push(a.side, *a.frame);
    for (auto& f : Drain(p)) pairs.push_back(std::move(f));
  }
  p.Flush();
  std::size_t expected = 0;
  for (int k = 0; k < 2000; ++k) expected += !s.left_dropped.count(k) && !s.right_dropped.count(k);
  ASSERT_EQ(pairs.size(), expected);
  for (const auto& f : pairs) ASSERT_EQ(f.left.sequence, f.right.sequence);
  // Every frame whose partner was dropped is unpaired: counts match the other side's drops.
  std::size_t left_orphans = 0, right_orphans = 0;
  for (int k = 0; k < 2000; ++k) {
    left_orphans += !s.left_dropped.count(k) && s.right_dropped.count(k);
    right_orphans += !s.right_dropped.count(k) && s.left_dropped.count(k);
  }
  EXPECT_EQ(p.stats().unpaired_left, left_orphans);
  EXPECT_EQ(p.stats().unpaired_right, right_orphans);
  EXPECT_NEAR(p.stats().mean_skew_ns, -4e6, kSkewTolNs);
  EXPECT_NEAR(p.stats().mean_abs_skew_ns, 4e6, 0.5e6);
}

TEST(FramePairer, PairsByTimeNotByIndex) {
  FramePairer p(Opts());
  // The right camera's frame k is taken at (k + 5.6) periods: nearest in time to left k + 6.
  for (int k = 0; k < 20; ++k) {
    p.Push(CameraSide::kLeft, FrameAt(k * kPeriodNs, k));
    p.Push(CameraSide::kRight, FrameAt(k * kPeriodNs + kPeriodNs * 56 / 10, k));
  }
  const auto pairs = Drain(p);
  ASSERT_FALSE(pairs.empty());
  for (const auto& f : pairs) {
    EXPECT_EQ(f.left.sequence, f.right.sequence + 6);
    EXPECT_NEAR(static_cast<double>(f.skew_ns()), -0.4 * kPeriodNs, 2.0);
  }
  EXPECT_EQ(p.stats().unpaired_left, 6u);  // left 0..5 have no right frame near them
}

TEST(FramePairer, OneDeadCameraIsBoundedAndCounted) {
  FramePairer::Options o = Opts();
  o.max_pending = 8;
  FramePairer p(o);
  for (int k = 0; k < 100; ++k) p.Push(CameraSide::kLeft, FrameAt(k * kPeriodNs, k));
  EXPECT_EQ(p.Pending(CameraSide::kLeft), 8u);
  EXPECT_EQ(p.stats().unpaired_left, 92u);
  EXPECT_FALSE(p.Pop());
  // The right camera comes back: pairing resumes with the frames still held.
  p.Push(CameraSide::kRight, FrameAt(99 * kPeriodNs + 1'000'000, 99));
  const auto pairs = Drain(p);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].left.sequence, 99u);
}

TEST(FramePairer, ChoosesTheNearestOfTwoCandidates) {
  FramePairer p(Opts());
  // Left frames at 0 and P, right at 0.45 P: nearer the first (0.45 P) than the second.
  p.Push(CameraSide::kLeft, FrameAt(0, 0));
  p.Push(CameraSide::kLeft, FrameAt(kPeriodNs, 1));
  p.Push(CameraSide::kRight, FrameAt(kPeriodNs * 45 / 100, 0));
  auto pairs = Drain(p);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].left.sequence, 0u);
  // Right at 1.9 P: 0.9 P from left 1 (beyond tolerance, so left 1 is unpaired), 0.1 P from
  // left 2.
  p.Push(CameraSide::kLeft, FrameAt(2 * kPeriodNs, 2));
  p.Push(CameraSide::kRight, FrameAt(kPeriodNs * 19 / 10, 2));
  pairs = Drain(p);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].left.sequence, 2u);
  EXPECT_EQ(p.stats().unpaired_left, 1u);
}

TEST(FramePairer, OutOfOrderDeliveryIsSorted) {
  FramePairer p(Opts());
  p.Push(CameraSide::kLeft, FrameAt(kPeriodNs, 1));
  p.Push(CameraSide::kLeft, FrameAt(0, 0));
  p.Push(CameraSide::kRight, FrameAt(100, 0));
  p.Push(CameraSide::kRight, FrameAt(kPeriodNs + 100, 1));
  const auto pairs = Drain(p);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].left.sequence, 0u);
  EXPECT_EQ(pairs[1].left.sequence, 1u);
}

TEST(FramePairer, OptionsAreChecked) {
  FramePairer::Options o;
  o.period_ns = 0;
  EXPECT_THROW(FramePairer{o}, InputError);
  o = FramePairer::Options{};
  o.tolerance_periods = 1.5;
  EXPECT_THROW(FramePairer{o}, InputError);
}

}  // namespace
}  // namespace facecap
