// WorkerPool: a fixed set of threads, started once, that run the CPU work a frame fans out (the
// frame stream's steps, the pose search's windows, the keypoints' mean shifts). Threads made per
// frame would each take one of glibc's malloc arenas, which keep their freed memory: the process
// would grow for thousands of frames.
//
// Waiting never blocks on work that has not started: the waiter runs it itself (parallel_for
// claims items until none is left, Task::wait runs its task when no worker has taken it), and
// waits only for items already running. Work may therefore fan out again from inside a task, and
// a pool whose workers are all busy runs the work serially on the waiting thread.
#pragma once
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace vkpose {

class WorkerPool {
 public:
  static unsigned hardware_threads();  // std::thread::hardware_concurrency(), at least 1

  explicit WorkerPool(unsigned threads = hardware_threads());
  ~WorkerPool();  // joins the workers; every Task and parallel_for has been waited for
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  unsigned size() const { return unsigned(threads_.size()); }

  // fn(0), ..., fn(count - 1) on the workers and the calling thread; returns when all have
  // finished. An exception thrown by one is rethrown here (the first thrown, when several are),
  // after every started item has finished; items not started by then are skipped.
  void parallel_for(size_t count, const std::function<void(size_t)>& fn);

  class Task;
  // `fn` on a worker, now or when one is free; the Task waits for it.
  Task run_async(std::function<void()> fn);

 private:
  struct Batch;
  bool claim(Batch& batch, size_t& item);  // under mutex_: the next item of `batch`, if any is left
  void run_item(std::unique_lock<std::mutex>& lock, Batch& batch, size_t item);  // unlocks while it runs
  void help_and_wait(Batch& batch);  // claims the rest of `batch`, then waits for its running items
  void work();  // a worker's loop

  std::mutex mutex_;
  std::condition_variable work_ready_, item_done_;
  std::vector<Batch*> queue_;  // batches with items left to claim, oldest first
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

// A function handed to run_async (it may not outlive its pool). Waiting (wait(), the destructor,
// assigning another Task) runs it on the waiting thread when no worker has started it yet.
class WorkerPool::Task {
 public:
  Task();  // empty; the special members are in the .cpp, where Batch is complete
  Task(Task&& other) noexcept;
  Task& operator=(Task&& other) noexcept;
  ~Task();

  bool valid() const { return batch_ != nullptr; }
  // Returns when the function has run; rethrows what it threw. The Task is then empty.
  void wait();

 private:
  friend class WorkerPool;
  Task(WorkerPool& pool, std::unique_ptr<Batch> batch);
  void finish() noexcept;  // waits, dropping the function's exception (destructor, assignment)

  WorkerPool* pool_ = nullptr;
  std::unique_ptr<Batch> batch_;
};

}  // namespace vkpose
