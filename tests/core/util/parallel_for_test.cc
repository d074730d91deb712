#include "core/util/parallel_for.h"

#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace hair4d {
namespace {

constexpr Split kSplits[] = {Split::kBlocks, Split::kInterleaved};

// How often each index of [begin, end) was visited, and by which worker.
struct Visits {
  std::vector<std::atomic<int>> count;
  std::vector<int> worker;
  explicit Visits(int n) : count(n), worker(n, -1) {}
};

Visits VisitAll(int begin, int end, int num_threads, Split split) {
  Visits visits(end - begin);
  ParallelFor(begin, end, num_threads, split, [&](const WorkerShare& share) {
    for (const int i : share) {
      ++visits.count[i - begin];
      visits.worker[i - begin] = share.worker();
    }
  });
  return visits;
}

TEST(ParallelFor, CoversEveryIndexExactlyOnce) {
  for (const Split split : kSplits) {
    for (const int threads : {1, 2, 3, 7, 64}) {
      const Visits visits = VisitAll(5, 105, threads, split);
      for (int i = 0; i < 100; ++i) {
        EXPECT_EQ(visits.count[i], 1) << "index " << 5 + i << ", " << threads << " threads";
      }
    }
  }
}

TEST(ParallelFor, OneThreadRunsOneWorkerOnTheCallingThread) {
  for (const Split split : kSplits) {
    int calls = 0;
    std::vector<int> order;
    ParallelFor(0, 10, 1, split, [&](const WorkerShare& share) {
      ++calls;  // not atomic: one worker, on this thread
      EXPECT_EQ(share.worker(), 0);
      for (const int i : share) order.push_back(i);
    });
    EXPECT_EQ(calls, 1);
    EXPECT_EQ(order, std::vector<int>({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  }
}

TEST(ParallelFor, MoreThreadsThanItemsGivesOneItemPerWorker) {
  EXPECT_EQ(NumWorkers(3, 8), 3);
  EXPECT_EQ(NumWorkers(0, 8), 1);
  EXPECT_EQ(NumWorkers(10, 0), 1);
  for (const Split split : kSplits) {
    std::atomic<int> calls{0};
    const Visits visits = [&] {
      Visits v(3);
      ParallelFor(0, 3, 8, split, [&](const WorkerShare& share) {
        ++calls;
        EXPECT_EQ(share.size(), 1);
        for (const int i : share) {
          ++v.count[i];
          v.worker[i] = share.worker();
        }
      });
      return v;
    }();
    EXPECT_EQ(calls, 3);
    EXPECT_EQ(std::set<int>(visits.worker.begin(), visits.worker.end()), std::set<int>({0, 1, 2}));
  }
}

TEST(ParallelFor, EmptyRangeCallsNothing) {
  for (const Split split : kSplits) {
    bool called = false;
    ParallelFor(4, 4, 4, split, [&](const WorkerShare&) { called = true; });
    ParallelFor(4, 2, 4, split, [&](const WorkerShare&) { called = true; });
    ParallelForEach(0, 0, 4, split, [&](int) { called = true; });
    EXPECT_FALSE(called);
  }
}

// The shares are the documented ones: blocks [n t / w, n (t + 1) / w), or every w-th index.
TEST(ParallelFor, SplitsAreBlocksOrInterleaved) {
  const Visits blocks = VisitAll(0, 10, 3, Split::kBlocks);
  EXPECT_EQ(blocks.worker, std::vector<int>({0, 0, 0, 1, 1, 1, 2, 2, 2, 2}));
  const Visits interleaved = VisitAll(0, 10, 3, Split::kInterleaved);
  EXPECT_EQ(interleaved.worker, std::vector<int>({0, 1, 2, 0, 1, 2, 0, 1, 2, 0}));
  const WorkerShare share(1, 2, 11, 4);
  EXPECT_EQ(share.size(), 3);
  std::vector<int> indices;
  for (const int i : share) indices.push_back(i);
  EXPECT_EQ(indices, std::vector<int>({2, 6, 10}));
  EXPECT_TRUE(WorkerShare(0, 5, 5, 1).empty());
}

TEST(ParallelFor, ForEachVisitsEveryIndex) {
  for (const Split split : kSplits) {
    std::vector<std::atomic<int>> count(50);
    ParallelForEach(0, 50, 4, split, [&](int i) { ++count[i]; });
    for (int i = 0; i < 50; ++i) EXPECT_EQ(count[i], 1) << i;
  }
}

TEST(ParallelFor, WorkerExceptionIsRethrownOnTheCallingThread) {
  for (const Split split : kSplits) {
    for (const int threads : {1, 4}) {
      std::atomic<int> finished{0};
      try {
        ParallelFor(0, 8, threads, split, [&](const WorkerShare& share) {
          for (const int i : share) {
            if (i == 5) throw std::runtime_error("index 5");
          }
          ++finished;
        });
        ADD_FAILURE() << "no exception, " << threads << " threads";
      } catch (const std::runtime_error& e) {
        EXPECT_EQ(std::string(e.what()), "index 5");
      }
      // The workers that did not throw ran to the end.
      if (threads > 1) {
        EXPECT_EQ(finished, 3);
      }
    }
  }
}

TEST(ParallelFor, LowestWorkersExceptionWins) {
  try {
    ParallelFor(0, 4, 4, Split::kBlocks, [&](const WorkerShare& share) {
      if (share.worker() >= 1) throw std::runtime_error("worker " + std::to_string(share.worker()));
    });
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "worker 1");
  }
}

}  // namespace
}  // namespace hair4d
