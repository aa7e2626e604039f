/**
 * @file parallel_for.hpp
 * @brief The one thread pool of the host code: run body(i) for every i in
 *        [0, n) on up to `threads` threads, with results that do not depend
 *        on the thread count.
 *
 * The work is cut the same way whatever the thread count: one item per
 * index.  Items are handed out in increasing index order to whichever thread
 * is free (evaluation times differ a lot -- a map block that is all free
 * space, an unstable gain candidate that ends early -- so a fixed split would
 * leave threads idle).  Only which thread runs an item varies from run to
 * run, so a body that writes nothing but its own index's results gives the
 * same bytes on 1 and on N threads.
 *
 * Exceptions: once a body throws, no further items are started, the items
 * already running finish, and the exception of the LOWEST index that threw
 * is rethrown on the calling thread.  Items are started in index order, so
 * that is the same exception a single-threaded run would throw.
 *
 * The calling thread works too: threads - 1 helper threads are started and
 * joined on every call (the calls are coarse: a map build, a GA generation,
 * a batch of step-sequence paths).
 */
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace armsim {

/**
 * body(i) for i = 0 .. n-1 on max(1, min(threads, n)) threads (the caller
 * is one of them).  `body` must be safe to call concurrently for different
 * indices.  @throws whatever body threw for the lowest failing index.
 */
template <class Body>
void parallel_for(std::size_t n, int threads, const Body& body) {
    const std::size_t nt = std::min<std::size_t>(threads > 1 ? static_cast<std::size_t>(threads) : 1, n);
    if (nt <= 1) {
        for (std::size_t i = 0; i < n; ++i) body(i);
        return;
    }
    std::atomic<std::size_t> next{0};
    std::mutex err_mu;
    std::exception_ptr err;
    std::size_t err_index = n;
    auto worker = [&] {
        for (;;) {
            const std::size_t i = next.fetch_add(1);
            if (i >= n) return;
            try {
                body(i);
            } catch (...) {
                std::lock_guard<std::mutex> lk(err_mu);
                if (i < err_index) {
                    err_index = i;
                    err = std::current_exception();
                }
                next = n;  // start nothing new
            }
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(nt - 1);
    for (std::size_t t = 1; t < nt; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
    if (err) std::rethrow_exception(err);
}

}  // namespace armsim
