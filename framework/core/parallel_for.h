// The one place that knows how to run CPU work in parallel: a persistent pool of worker threads.
// Every threaded CPU back end goes through ParallelFor, so the thread count is set in one place
// (CCGS_NUM_THREADS, else the hardware concurrency). The pool is fork-safe: a child of fork()
// (an isolated stage's process) starts a pool of its own on its first parallel loop.
#pragma once

#include <cstdint>
#include <functional>

namespace ccgs::core {

// Number of threads ParallelFor uses.
int ThreadCount();
// Overrides the thread count (1 = run inline). Takes effect for later calls.
void SetThreadCount(int threads);

// Calls body(begin, end) over disjoint chunks covering [0, n). Chunks are at least `grain` long.
// Exceptions thrown by the body are rethrown (the first one) on the calling thread.
void ParallelForRange(std::int64_t n, std::int64_t grain,
                      const std::function<void(std::int64_t, std::int64_t)>& body);

// Calls body(i) for every i in [0, n), in parallel.
template <typename Body>
void ParallelFor(std::int64_t n, Body&& body, std::int64_t grain = 1) {
  ParallelForRange(n, grain, [&body](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) body(i);
  });
}

}  // namespace ccgs::core
