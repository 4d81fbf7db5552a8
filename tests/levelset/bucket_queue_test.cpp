// The fast-marching bucket queue: bucket order, first in first out within a bucket, times far beyond
// the directly held buckets, and pushes into the bucket being popped.
#include "bucket_queue.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace lm::detail {
namespace {

TEST(BucketQueue, PopsInBucketOrderAndFifoWithinABucket) {
  BucketQueue q(0.5);
  q.push(1, 1.2);  // bucket 2
  q.push(2, 0.1);  // bucket 0
  q.push(3, 1.4);  // bucket 2, after id 1
  q.push(4, 0.6);  // bucket 1
  q.push(5, 1e4);  // far beyond the ring: waits in the overflow heap
  q.push(6, 1e4 + 0.2);
  std::vector<int64_t> got;
  int64_t id;
  while (q.pop(id)) got.push_back(id);
  EXPECT_EQ(got, (std::vector<int64_t>{2, 4, 1, 3, 5, 6}));
}

TEST(BucketQueue, EarlierTimesJoinTheCurrentBucketAndPushesDuringPopsAreServed) {
  BucketQueue q(1.0);
  q.push(1, 5.5);
  int64_t id;
  ASSERT_TRUE(q.pop(id));
  EXPECT_EQ(id, 1);
  q.push(2, 0.5);  // earlier than the current bucket (rounding): served next, not lost
  q.push(3, 5.9);  // same bucket as the one being popped
  q.push(4, 6.1);
  std::vector<int64_t> got;
  while (q.pop(id)) got.push_back(id);
  EXPECT_EQ(got, (std::vector<int64_t>{2, 3, 4}));
}

TEST(BucketQueue, RandomTimesComeOutSortedByBucket) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> t(0, 5000);
  BucketQueue q(0.25);
  std::vector<double> time(20000);
  for (size_t n = 0; n < time.size(); ++n) q.push(int64_t(n), time[n] = t(rng));
  int64_t id, count = 0;
  double last = -1;
  while (q.pop(id)) {
    const double b = std::floor(time[size_t(id)] / 0.25);
    EXPECT_GE(b, last);
    last = b;
    ++count;
  }
  EXPECT_EQ(count, int64_t(time.size()));
}

}  // namespace
}  // namespace lm::detail
