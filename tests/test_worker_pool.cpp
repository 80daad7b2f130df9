// WorkerPool (core/worker_pool.h): every item runs once, fan-out from inside items finishes with
// more items than workers, a busy pool runs the work on the waiter, an item's exception reaches
// the waiter and leaves the pool usable, and many short rounds (also under ThreadSanitizer:
// tests/thread_sanitizer/) find no race.
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <numeric>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/worker_pool.h"

namespace vkpose {
namespace {

TEST(WorkerPool, ParallelForRunsEveryItemOnce) {
  for (unsigned threads : {0u, 1u, 3u}) {
    WorkerPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (size_t count : {0u, 1u, 2u, 7u, 100u}) {
      std::vector<std::atomic<int>> runs(count);
      pool.parallel_for(count, [&](size_t i) { ++runs[i]; });
      for (size_t i = 0; i < count; ++i) EXPECT_EQ(runs[i].load(), 1) << threads << " threads, item " << i << " of " << count;
    }
  }
}

// The frame's shape: a task (the stream's after step) fans out windows, each fans out keypoints;
// every level has more items than the pool has workers.
TEST(WorkerPool, NestedFanOutWithMoreItemsThanWorkersFinishes) {
  WorkerPool pool(2);
  std::atomic<int> leaves{0};
  auto frame = [&] {
    pool.parallel_for(5, [&](size_t) {
      pool.parallel_for(7, [&](size_t) { pool.parallel_for(3, [&](size_t) { ++leaves; }); });
    });
  };
  WorkerPool::Task a = pool.run_async(frame), b = pool.run_async(frame);
  frame();
  a.wait();
  b.wait();
  EXPECT_EQ(leaves.load(), 3 * 5 * 7 * 3);
  EXPECT_FALSE(a.valid());
}

// A pool whose one worker is held runs a parallel_for and a Task on the waiting thread.
TEST(WorkerPool, ABusyPoolRunsTheWorkOnTheWaiter) {
  WorkerPool pool(1);
  std::mutex m;
  std::condition_variable cv;
  bool held = false, release = false;
  WorkerPool::Task blocker = pool.run_async([&] {
    std::unique_lock lock(m);
    held = true;
    cv.notify_all();
    cv.wait(lock, [&] { return release; });
  });
  {
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return held; });
  }
  std::vector<std::thread::id> ran(6);
  pool.parallel_for(ran.size(), [&](size_t i) { ran[i] = std::this_thread::get_id(); });
  for (const std::thread::id& id : ran) EXPECT_EQ(id, std::this_thread::get_id());
  std::thread::id task_thread;
  WorkerPool::Task task = pool.run_async([&] { task_thread = std::this_thread::get_id(); });
  task.wait();
  EXPECT_EQ(task_thread, std::this_thread::get_id());
  {
    std::lock_guard lock(m);
    release = true;
  }
  cv.notify_all();
  blocker.wait();
}

TEST(WorkerPool, AnExceptionReachesTheWaiterAndThePoolStaysUsable) {
  WorkerPool pool(2);
  for (int round = 0; round < 20; ++round) {
    std::atomic<int> ran{0};
    try {
      pool.parallel_for(50, [&](size_t i) {
        ++ran;
        if (i == 3) throw InputError("item 3");
      });
      ADD_FAILURE() << "no exception";
    } catch (const InputError& e) {
      EXPECT_STREQ(e.what(), "item 3");
    }
    EXPECT_GE(ran.load(), 1);  // items not started when item 3 threw are skipped
    WorkerPool::Task task = pool.run_async([] { throw Error("task"); });
    EXPECT_THROW(task.wait(), Error);
    EXPECT_FALSE(task.valid());
    task.wait();  // an empty Task: nothing to wait for
    std::atomic<int> after{0};
    pool.parallel_for(10, [&](size_t) { ++after; });
    EXPECT_EQ(after.load(), 10);
  }
}

// Dropping a Task (its destructor, or assigning another) waits for its function, whose exception
// nobody asked for is dropped.
TEST(WorkerPool, ADroppedTaskStillRunsItsFunction) {
  WorkerPool pool(1);
  std::atomic<int> ran{0};
  {
    WorkerPool::Task t = pool.run_async([&] { ++ran; });
    t = pool.run_async([&] { ++ran; });
    WorkerPool::Task thrower = pool.run_async([&] {
      ++ran;
      throw Error("dropped");
    });
  }
  EXPECT_EQ(ran.load(), 3);
}

TEST(WorkerPool, DestructionWithNothingQueued) {
  for (unsigned threads : {0u, 1u, 4u}) {
    { WorkerPool idle(threads); }
    WorkerPool used(threads);
    std::atomic<int> ran{0};
    used.parallel_for(9, [&](size_t) { ++ran; });
    used.run_async([&] { ++ran; }).wait();
    EXPECT_EQ(ran.load(), 10);
  }
}

// Many short rounds of the stream's pattern (two Tasks beside the caller's work, nested fan-out)
// on fresh and reused pools: a lost wake-up would hang, a race would be reported by TSan.
TEST(WorkerPool, ManyRoundsOfNestedWorkGiveTheSums) {
  WorkerPool reused(3);
  for (int round = 0; round < 300; ++round) {
    WorkerPool fresh(2);
    for (WorkerPool* pool : {&reused, &fresh}) {
      std::vector<long> sums(4, 0);
      auto fan = [&](size_t slot) {
        std::vector<long> parts(6, 0);
        pool->parallel_for(parts.size(), [&](size_t i) {
          std::vector<long> leaf(3, 0);
          pool->parallel_for(leaf.size(), [&](size_t j) { leaf[j] = long(slot * 100 + i * 10 + j); });
          parts[i] = std::accumulate(leaf.begin(), leaf.end(), 0L);
        });
        sums[slot] = std::accumulate(parts.begin(), parts.end(), 0L);
      };
      WorkerPool::Task a = pool->run_async([&] { fan(0); });
      WorkerPool::Task b = pool->run_async([&] { fan(1); });
      pool->parallel_for(2, [&](size_t i) { fan(2 + i); });
      a.wait();
      b.wait();
      for (size_t slot = 0; slot < sums.size(); ++slot)
        ASSERT_EQ(sums[slot], long(slot * 100 * 18 + 10 * 3 * 15 + 6 * 3)) << "round " << round << ", slot " << slot;
    }
  }
}

}  // namespace
}  // namespace vkpose
