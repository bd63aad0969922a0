// parallel_chunks and parallel_tasks (util/threads.hpp): every chunk and task
// runs once, the chunks depend on n and grain only, exceptions come back.
#include <catch2/catch.hpp>

#include <atomic>
#include <stdexcept>
#include <utility>
#include <vector>

#include "grainwave/util/threads.hpp"

using namespace grainwave;

namespace {

/// Restores grainwave's thread count at the end of a test.
struct KeepThreads {
  int before = threads();
  ~KeepThreads() { set_threads(before); }
};

}  // namespace

TEST_CASE("parallel_chunks: every chunk once, the same chunks for every thread count", "[unit][threads]") {
  const KeepThreads keep;
  for (const long n : {0L, 1L, 7L, 1000L, 1001L}) {
    for (const long grain : {1L, 3L, 64L, 5000L}) {
      std::vector<std::pair<long, long>> first;
      for (const int t : {1, 2, 3, 8}) {
        INFO("n " << n << ", grain " << grain << ", threads " << t);
        set_threads(t);
        const std::size_t chunks = n > 0 ? std::size_t((n + grain - 1) / grain) : 0;
        std::vector<std::pair<long, long>> seen(chunks, {-1, -1});
        std::vector<std::atomic<int>> runs(chunks);
        std::vector<int> covered(static_cast<std::size_t>(n), 0);
        parallel_chunks(n, grain, [&](long begin, long end) {
          const std::size_t c = std::size_t(begin / grain);
          ++runs[c];
          seen[c] = {begin, end};
          for (long i = begin; i < end; ++i) ++covered[std::size_t(i)];
        });
        for (std::size_t c = 0; c < chunks; ++c) {
          CHECK(runs[c] == 1);
          CHECK(seen[c].first == long(c) * grain);
          CHECK(seen[c].second == std::min(n, (long(c) + 1) * grain));
        }
        for (int x : covered) CHECK(x == 1);
        if (t == 1) first = seen;
        CHECK(seen == first);
      }
    }
  }
}

TEST_CASE("parallel_chunks: per-chunk partial sums summed in chunk order give the same bits for any thread count",
          "[unit][threads]") {
  const KeepThreads keep;
  const long n = 100000, grain = 4096;
  std::vector<double> x(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i) x[std::size_t(i)] = 1.0 / double(i + 1) * (i % 3 ? 1.0 : -0.7);
  std::vector<double> totals;
  for (const int t : {1, 2, 3}) {
    set_threads(t);
    std::vector<double> partial(static_cast<std::size_t>((n + grain - 1) / grain), 0.0);
    parallel_chunks(n, grain, [&](long begin, long end) {
      double s = 0.0;
      for (long i = begin; i < end; ++i) s += x[std::size_t(i)];
      partial[std::size_t(begin / grain)] = s;
    });
    double total = 0.0;
    for (double s : partial) total += s;
    totals.push_back(total);
  }
  CHECK(totals[1] == totals[0]);
  CHECK(totals[2] == totals[0]);
}

TEST_CASE("parallel_chunks and parallel_tasks rethrow a body's exception after every chunk has run",
          "[unit][threads]") {
  const KeepThreads keep;
  for (const int t : {1, 2}) {
    set_threads(t);
    INFO("threads " << t);
    std::atomic<int> chunks{0};
    // With one thread the chunks run in order and the throw ends the loop;
    // with several, every chunk runs and the error comes back afterwards.
    CHECK_THROWS_WITH(parallel_chunks(10, 1,
                                      [&](long begin, long) {
                                        ++chunks;
                                        if (begin == 9) throw std::runtime_error("chunk 9");
                                      }),
                      "chunk 9");
    CHECK(chunks == 10);
    std::atomic<int> tasks{0};
    CHECK_THROWS_WITH(parallel_tasks(6,
                                     [&](int i) {
                                       ++tasks;
                                       if (i == 5) throw std::invalid_argument("task 5");
                                     }),
                      "task 5");
    CHECK(tasks == 6);
  }
}

TEST_CASE("parallel_tasks: every task once, and inside it parallel_chunks runs its chunks in order on that thread",
          "[unit][threads]") {
  const KeepThreads keep;
  set_threads(2);
  const int count = 5;
  std::vector<std::atomic<int>> runs(static_cast<std::size_t>(count));
  std::vector<std::vector<long>> order(static_cast<std::size_t>(count));
  parallel_tasks(count, [&](int i) {
    ++runs[std::size_t(i)];
    parallel_chunks(20, 3, [&](long begin, long) { order[std::size_t(i)].push_back(begin); });
  });
  std::vector<long> in_order;
  for (long b = 0; b < 20; b += 3) in_order.push_back(b);
  for (int i = 0; i < count; ++i) {
    CHECK(runs[std::size_t(i)] == 1);
    CHECK(order[std::size_t(i)] == in_order);
  }
  parallel_tasks(0, [&](int) { FAIL("no task expected"); });
}
