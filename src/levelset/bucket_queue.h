// A monotone bucket queue for fast marching (Dial's algorithm as Tsitsiklis 1995 applies it to the
// Eikonal equation): arrival times are binned into buckets of width w, popped bucket by bucket, and
// first in first out within a bucket. When w is no larger than the smallest time a front needs to
// cross one sample, samples of one bucket hardly depend on each other, so the order inside a bucket
// barely matters and the O(log n) heap becomes O(1) per operation. Internal to lm_levelset.
#pragma once
#include <cmath>
#include <cstdint>
#include <functional>
#include <queue>
#include <utility>
#include <vector>

namespace lm::detail {

class BucketQueue {
 public:
  explicit BucketQueue(double width) : inv_(1 / width), ring_(kRing) {}

  // The bucket of time t: a sample already queued at t0 need not be queued again at t < t0 while
  // bucket(t) == bucket(t0), since its entry is popped in that bucket anyway.
  double bucket(double t) const { return std::floor(t * inv_); }

  // Queues `id` at time t (t >= the time of the last pop, up to rounding: earlier times join the
  // current bucket).
  void push(int64_t id, double t) {
    const double b = bucket(t);
    const int64_t bucket = b < double(cursor_) ? cursor_ : (b > 4e18 ? int64_t(4e18) : int64_t(b));
    if (bucket - cursor_ >= kRing) {
      overflow_.push({bucket, id});
      return;
    }
    ring_[size_t(bucket & (kRing - 1))].push_back(id);
    ++inRing_;
  }

  // The next id in bucket order; false when the queue is empty.
  bool pop(int64_t& id) {
    for (;;) {
      std::vector<int64_t>& cur = ring_[size_t(cursor_ & (kRing - 1))];
      if (pos_ < cur.size()) {
        id = cur[pos_++];
        return true;
      }
      inRing_ -= int64_t(cur.size());
      if (cur.capacity() > (size_t(1) << 16)) std::vector<int64_t>().swap(cur);  // a burst: give it back
      cur.clear();
      pos_ = 0;
      if (inRing_ == 0) {
        if (overflow_.empty()) return false;
        cursor_ = overflow_.top().first;
      } else {
        ++cursor_;
      }
      while (!overflow_.empty() && overflow_.top().first - cursor_ < kRing) {
        ring_[size_t(overflow_.top().first & (kRing - 1))].push_back(overflow_.top().second);
        ++inRing_;
        overflow_.pop();
      }
    }
  }

 private:
  static constexpr int64_t kRing = 1 << 12;  // buckets held directly; later ones wait in `overflow_`
  double inv_;
  int64_t cursor_ = 0, inRing_ = 0;
  size_t pos_ = 0;
  std::vector<std::vector<int64_t>> ring_;
  std::priority_queue<std::pair<int64_t, int64_t>, std::vector<std::pair<int64_t, int64_t>>, std::greater<>> overflow_;
};

}  // namespace lm::detail
