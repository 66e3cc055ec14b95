#include "framework/core/parallel_for.h"

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "framework/core/crash_report.h"

namespace ccgs::core {
namespace {

int DefaultThreadCount() {
  if (const char* env = std::getenv("CCGS_NUM_THREADS")) {
    const int n = std::atoi(env);
    if (n > 0) return n;
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

// Workers wait for a job, pull chunk indices from the job's own atomic counter, and report
// completion. Each job is a state of its own that the caller keeps until every worker that joined
// it has left: a worker still leaving one job can never take a chunk of the next (run twice, while
// another chunk of it is never run, and the count of pending chunks broken).
class ThreadPool {
 public:
  explicit ThreadPool(int threads) {
    for (int i = 0; i + 1 < threads; ++i) {
      workers_.emplace_back([this] {
        PrepareThreadForCrashReports();  // a stage's work that overflows a worker's stack is still named
        WorkerLoop();
      });
    }
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }
  int size() const { return static_cast<int>(workers_.size()) + 1; }

  void Run(std::int64_t chunks, const std::function<void(std::int64_t)>& chunk_body) {
    std::unique_lock<std::mutex> run_lock(run_mutex_);  // one job at a time; nested calls run inline
    Job job(chunk_body, chunks);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = &job;
      ++generation_;
    }
    wake_.notify_all();
    Work(job);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return job.pending == 0 && job.active == 0; });
    job_ = nullptr;
    if (job.error) std::rethrow_exception(job.error);
  }

 private:
  struct Job {
    Job(const std::function<void(std::int64_t)>& b, std::int64_t n) : body(b), chunks(n), pending(n) {}
    const std::function<void(std::int64_t)>& body;
    const std::int64_t chunks;
    std::atomic<std::int64_t> next{0};
    std::int64_t pending;  // chunks not finished (under mutex_)
    int active = 0;        // workers inside Work(*this) (under mutex_)
    std::exception_ptr error;
  };

  void WorkerLoop() {
    std::uint64_t seen = 0;
    for (;;) {
      Job* job = nullptr;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
        if (stopping_) return;
        seen = generation_;
        job = job_;
        if (!job) continue;  // woken late: that job is over
        ++job->active;
      }
      Work(*job);
      std::lock_guard<std::mutex> lock(mutex_);
      if (--job->active == 0 && job->pending == 0) done_.notify_all();
    }
  }
  void Work(Job& job) {
    for (;;) {
      const std::int64_t chunk = job.next.fetch_add(1);
      if (chunk >= job.chunks) return;
      std::exception_ptr error;
      try {
        job.body(chunk);
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (error && !job.error) job.error = error;
      if (--job.pending == 0 && job.active == 0) done_.notify_all();
    }
  }

  std::vector<std::thread> workers_;
  std::mutex run_mutex_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  Job* job_ = nullptr;  // the job running now (under mutex_)
  std::uint64_t generation_ = 0;
  bool stopping_ = false;
};

std::mutex g_pool_mutex;
int g_thread_count = 0;
ThreadPool* g_pool = nullptr;
thread_local bool t_inside_parallel = false;

// fork() copies only the calling thread: a child would find a pool whose workers do not exist and
// wait for them forever. The pool's lock is held across the fork (so no other thread is half-way
// through creating or replacing the pool), and the child forgets the pool it inherited (leaked,
// as its workers cannot be joined) and starts its own on its first parallel loop.
void LockPoolForFork() { g_pool_mutex.lock(); }
void UnlockPoolAfterFork() { g_pool_mutex.unlock(); }
void ResetPoolInChild() {
  g_pool = nullptr;
  g_pool_mutex.unlock();
}

void InstallForkHandlers() {
  static const bool installed = [] {
    ::pthread_atfork(LockPoolForFork, UnlockPoolAfterFork, ResetPoolInChild);
    return true;
  }();
  (void)installed;
}

ThreadPool& Pool() {
  InstallForkHandlers();
  std::lock_guard<std::mutex> lock(g_pool_mutex);
  if (g_thread_count == 0) g_thread_count = DefaultThreadCount();
  if (!g_pool || g_pool->size() != g_thread_count) {
    delete g_pool;
    g_pool = new ThreadPool(g_thread_count);  // lives until exit: workers must outlast static users
  }
  return *g_pool;
}

}  // namespace

int ThreadCount() {
  std::lock_guard<std::mutex> lock(g_pool_mutex);
  if (g_thread_count == 0) g_thread_count = DefaultThreadCount();
  return g_thread_count;
}

void SetThreadCount(int threads) {
  std::lock_guard<std::mutex> lock(g_pool_mutex);
  g_thread_count = std::max(1, threads);
}

void ParallelForRange(std::int64_t n, std::int64_t grain,
                      const std::function<void(std::int64_t, std::int64_t)>& body) {
  if (n <= 0) return;
  grain = std::max<std::int64_t>(1, grain);
  const int threads = ThreadCount();
  if (threads == 1 || n <= grain || t_inside_parallel) {
    body(0, n);
    return;
  }
  // A few chunks per thread balances uneven work (tiles with many Gaussians) without much overhead.
  const std::int64_t chunk = std::max<std::int64_t>(grain, (n + threads * 4 - 1) / (threads * 4));
  const std::int64_t chunks = (n + chunk - 1) / chunk;
  Pool().Run(chunks, [&](std::int64_t c) {
    const bool was_inside = t_inside_parallel;
    t_inside_parallel = true;
    const std::int64_t begin = c * chunk;
    try {
      body(begin, std::min(n, begin + chunk));
    } catch (...) {
      t_inside_parallel = was_inside;
      throw;
    }
    t_inside_parallel = was_inside;
  });
}

}  // namespace ccgs::core
