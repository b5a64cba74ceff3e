#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "util/latency_histogram.h"
#include "util/recent_values.h"

namespace facecap {
namespace {

constexpr std::int64_t kSecond = 1'000'000'000;

TEST(RecentValues, QuantilesAreTheRankedValues) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ms(1.0, 40.0);
  RecentValues recent(10 * kSecond);
  LatencyHistogram histogram;
  std::vector<double> all;
  for (int i = 0; i < 600; ++i) {
    const double v = ms(rng);
    recent.Add(i * kSecond / 60, v);
    histogram.Add(v);
    all.push_back(v);
  }
  ASSERT_EQ(recent.size(), 600u);
  std::sort(all.begin(), all.end());
  for (const double q : {0.01, 0.5, 0.9, 0.99, 1.0}) {
    const double expected = all[static_cast<std::size_t>(q * 599.0)];
    EXPECT_DOUBLE_EQ(recent.Quantile(q), expected) << "q = " << q;
    // The same rank as the whole run's histogram, whose answer is the upper edge of a 0.1 ms bin.
    EXPECT_NEAR(histogram.Percentile(q), expected, LatencyHistogram::kBinMs) << "q = " << q;
    EXPECT_GE(histogram.Percentile(q), expected) << "q = " << q;
  }
}

TEST(RecentValues, ForgetsAStartUpSpikeOnceItIsOlderThanTheWindow) {
  RecentValues recent(10 * kSecond);
  LatencyHistogram whole_run;
  std::int64_t t = 0;
  for (int i = 0; i < 100; ++i, t += kSecond / 50) {  // two slow seconds at start-up, 50 Hz
    recent.Add(t, 30.0);
    whole_run.Add(30.0);
  }
  for (int i = 0; i < 1000; ++i, t += kSecond / 50) {  // then twenty seconds at 8 ms
    recent.Add(t, 8.0);
    whole_run.Add(8.0);
  }
  EXPECT_DOUBLE_EQ(recent.Quantile(0.99), 8.0);
  EXPECT_EQ(recent.size(), 500u);               // ten seconds at 50 per second
  EXPECT_GT(whole_run.Percentile(0.99), 29.0);  // what the status bar showed before
}

TEST(RecentValues, ExpireAloneEmptiesAPausedWindowAndTheEdgeIsExclusive) {
  RecentValues recent(5 * kSecond);
  recent.Add(0, 12.0);
  recent.Add(1, 13.0);
  recent.Expire(5 * kSecond);  // the value at 0 is exactly one window old: gone
  ASSERT_EQ(recent.size(), 1u);
  EXPECT_DOUBLE_EQ(recent.Quantile(0.5), 13.0);
  recent.Expire(5 * kSecond + 1);
  EXPECT_EQ(recent.size(), 0u);
  EXPECT_DOUBLE_EQ(recent.Quantile(0.99), 0.0);
}

TEST(RecentValues, NonFiniteValuesAreNotKept) {
  RecentValues recent(kSecond);
  recent.Add(0, std::numeric_limits<double>::quiet_NaN());
  recent.Add(1, std::numeric_limits<double>::infinity());
  recent.Add(2, 4.0);
  ASSERT_EQ(recent.size(), 1u);
  EXPECT_DOUBLE_EQ(recent.Quantile(0.99), 4.0);
  recent.Clear();
  EXPECT_EQ(recent.size(), 0u);
}

}  // namespace
}  // namespace facecap
