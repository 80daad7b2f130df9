#include "core/worker_pool.h"

#include <algorithm>

namespace vkpose {

// One parallel_for's items, or one run_async function (count 1). Every field but fn is guarded
// by the pool's mutex.
struct WorkerPool::Batch {
  const std::function<void(size_t)>* fn = nullptr;
  std::function<void(size_t)> owned;  // run_async's function (fn points here)
  size_t count = 0, next = 0;         // items [next, count) are not claimed yet
  size_t running = 0;                 // claimed and not finished
  std::exception_ptr error;           // the first an item threw
};

unsigned WorkerPool::hardware_threads() { return std::max(1u, std::thread::hardware_concurrency()); }

WorkerPool::WorkerPool(unsigned threads) {
  threads_.reserve(threads);
  for (unsigned i = 0; i < threads; ++i) threads_.emplace_back([this] { work(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  work_ready_.notify_all();
  for (std::thread& t : threads_) t.join();
}

bool WorkerPool::claim(Batch& b, size_t& item) {
  if (b.next == b.count) return false;
  item = b.next++;
  ++b.running;
  if (b.next == b.count) std::erase(queue_, &b);
  return true;
}

void WorkerPool::run_item(std::unique_lock<std::mutex>& lock, Batch& b, size_t item) {
  lock.unlock();
  std::exception_ptr error;
  try {
    (*b.fn)(item);
  } catch (...) {
    error = std::current_exception();
  }
  lock.lock();
  if (error && !b.error) {
    b.error = error;
    if (b.next < b.count) b.next = b.count, std::erase(queue_, &b);  // the rest is skipped
  }
  // The batch's owner may destroy it once its last item is done: `b` is not touched after this.
  if (--b.running == 0) item_done_.notify_all();
}

void WorkerPool::help_and_wait(Batch& b) {
  std::unique_lock lock(mutex_);
  size_t item = 0;
  while (claim(b, item)) run_item(lock, b, item);
  item_done_.wait(lock, [&] { return b.running == 0; });
}

void WorkerPool::work() {
  std::unique_lock lock(mutex_);
  for (;;) {
    work_ready_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, nothing queued
    Batch& b = *queue_.front();  // a queued batch has an item left
    size_t item = 0;
    claim(b, item);
    run_item(lock, b, item);
  }
}

void WorkerPool::parallel_for(size_t count, const std::function<void(size_t)>& fn) {
  Batch b;
  b.fn = &fn;
  b.count = count;
  if (count > 1) {
    {
      std::lock_guard lock(mutex_);
      queue_.push_back(&b);
    }
    work_ready_.notify_all();
  }
  help_and_wait(b);
  if (b.error) std::rethrow_exception(b.error);
}

WorkerPool::Task WorkerPool::run_async(std::function<void()> fn) {
  auto b = std::make_unique<Batch>();
  b->owned = [fn = std::move(fn)](size_t) { fn(); };
  b->fn = &b->owned;
  b->count = 1;
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(b.get());
  }
  work_ready_.notify_one();
  return Task(*this, std::move(b));
}

WorkerPool::Task::Task(WorkerPool& pool, std::unique_ptr<Batch> batch) : pool_(&pool), batch_(std::move(batch)) {}

WorkerPool::Task::Task() = default;
WorkerPool::Task::Task(Task&& other) noexcept = default;

WorkerPool::Task& WorkerPool::Task::operator=(Task&& other) noexcept {
  if (this != &other) {
    finish();
    pool_ = other.pool_;
    batch_ = std::move(other.batch_);
  }
  return *this;
}

WorkerPool::Task::~Task() { finish(); }

void WorkerPool::Task::wait() {
  if (!batch_) return;
  pool_->help_and_wait(*batch_);
  const std::exception_ptr error = batch_->error;
  batch_.reset();
  if (error) std::rethrow_exception(error);
}

void WorkerPool::Task::finish() noexcept {
  try {
    wait();
  } catch (...) {
    // the function's exception: the Task was dropped without asking for it
  }
}

}  // namespace vkpose
