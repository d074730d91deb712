#include "core/util/parallel_for.h"

#include <algorithm>
#include <cassert>
#include <exception>
#include <limits>
#include <thread>
#include <vector>

namespace hair4d {
namespace {

WorkerShare ShareOf(int worker, int num_workers, int begin, int end, Split split) {
  if (split == Split::kInterleaved) return WorkerShare(worker, begin + worker, end, num_workers);
  const std::int64_t n = static_cast<std::int64_t>(end) - begin;
  const int first = static_cast<int>(begin + n * worker / num_workers);
  const int last = static_cast<int>(begin + n * (worker + 1) / num_workers);
  return WorkerShare(worker, first, last, 1);
}

}  // namespace

WorkerShare::WorkerShare(int worker, int first, int end, int step)
    : worker_(worker), first_(first), step_(step), size_(0) {
  assert(step >= 1);
  if (first < end) {
    size_ = static_cast<int>((static_cast<std::int64_t>(end) - first + step - 1) / step);
  }
}

int NumWorkers(int num_items, int num_threads) {
  return std::clamp(num_threads, 1, std::max(1, num_items));
}

int HardwareThreads() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

void ParallelFor(int begin, int end, int num_threads, Split split,
                 const std::function<void(const WorkerShare& share)>& fn) {
  if (end <= begin) return;
  const int num_workers =
      NumWorkers(static_cast<int>(std::min<std::int64_t>(static_cast<std::int64_t>(end) - begin,
                                                         std::numeric_limits<int>::max())),
                 num_threads);
  if (num_workers == 1) {
    fn(ShareOf(0, 1, begin, end, split));
    return;
  }
  std::vector<std::exception_ptr> errors(num_workers);
  auto run = [&](int worker) {
    try {
      fn(ShareOf(worker, num_workers, begin, end, split));
    } catch (...) {
      errors[worker] = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  threads.reserve(num_workers - 1);
  try {
    for (int worker = 1; worker < num_workers; ++worker) threads.emplace_back(run, worker);
  } catch (...) {  // a thread could not be started: let the started ones finish
    for (std::thread& thread : threads) thread.join();
    throw;
  }
  run(0);
  for (std::thread& thread : threads) thread.join();
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
}

}  // namespace hair4d
