// Fan-out of an index range over worker threads: the per-row, per-label, per-camera and
// per-query loops of the stages. One call starts the workers and joins them; the calling
// thread runs worker 0, and with one worker no thread is started at all.
//
// The split of [begin, end) between the workers is fixed by the call (Split, number of
// workers), never by timing, so per-worker state (scratch buffers, running minima) sees
// the same indices on every run with the same thread count. A caller's result must still
// not depend on the split: a worker writes only what its indices own, or per-worker
// partials that the caller merges in a split-independent way.
//
// An exception thrown by a worker stops that worker's share; the other workers finish
// theirs, then the exception of the lowest-numbered worker that threw is re-thrown on
// the calling thread.
#pragma once

#include <cstdint>
#include <functional>

namespace hair4d {

// How ParallelFor splits [begin, end) (n indices) between w workers.
enum class Split {
  // Worker t gets the block [begin + n·t / w, begin + n·(t + 1) / w): for indices of even
  // cost, or when neighbouring indices share cache lines.
  kBlocks,
  // Worker t gets begin + t, begin + t + w, begin + t + 2w, ...: for indices whose cost
  // comes in runs (the rows of a mask, the labels of a band), which blocks would leave to
  // one worker.
  kInterleaved,
};

// The indices of one worker, in increasing order: `for (int i : share)`.
class WorkerShare {
 public:
  // Enough of an input iterator for a range-for.
  class Iterator {
   public:
    Iterator(std::int64_t index, int step) : index_(index), step_(step) {}
    int operator*() const { return static_cast<int>(index_); }
    Iterator& operator++() {
      index_ += step_;
      return *this;
    }
    bool operator==(const Iterator& other) const { return index_ == other.index_; }
    bool operator!=(const Iterator& other) const { return index_ != other.index_; }

   private:
    std::int64_t index_;  // 64 bits: the index past the last one may exceed INT_MAX
    int step_;
  };

  // Indices first, first + step, ... below `end`; step >= 1.
  WorkerShare(int worker, int first, int end, int step);

  int worker() const { return worker_; }  // in [0, number of workers)
  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  Iterator begin() const { return Iterator(first_, step_); }
  Iterator end() const {
    return Iterator(first_ + static_cast<std::int64_t>(size_) * step_, step_);
  }

 private:
  int worker_;
  int first_;
  int step_;
  int size_;
};

// The number of workers ParallelFor runs for `num_items` indices on `num_threads`
// threads: num_threads clamped to [1, max(1, num_items)]. For sizing per-worker state.
int NumWorkers(int num_items, int num_threads);

// std::thread::hardware_concurrency(), or 1 where it is unknown.
int HardwareThreads();

// Runs fn(share) once for each of the NumWorkers(end - begin, num_threads) workers,
// each with its share of [begin, end) under `split`, and returns when all are done.
// Does not call fn when the range is empty (end <= begin).
void ParallelFor(int begin, int end, int num_threads, Split split,
                 const std::function<void(const WorkerShare& share)>& fn);

// ParallelFor calling fn(i) for each index i of each share.
template <typename Fn>
void ParallelForEach(int begin, int end, int num_threads, Split split, const Fn& fn) {
  ParallelFor(begin, end, num_threads, split, [&fn](const WorkerShare& share) {
    for (const int i : share) fn(i);
  });
}

}  // namespace hair4d
