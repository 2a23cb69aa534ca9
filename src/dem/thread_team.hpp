#pragma once
// A fixed team of worker threads for fork-join loops inside one simulation step. Work is split
// into the same blocks whatever the number of threads, and every reduction is done per block and
// then summed in block order, so results do not depend on the thread count.

#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

namespace demlab::dem {

class ThreadTeam {
  public:
    explicit ThreadTeam(int threads);
    ~ThreadTeam();
    ThreadTeam(const ThreadTeam&) = delete;
    ThreadTeam& operator=(const ThreadTeam&) = delete;

    int size() const { return threads_; }
    /// Runs task(thread_index) on every thread of the team (index 0 on the caller) and waits.
    void run(const std::function<void(int)>& task);

  private:
    void worker_loop(int index);

    int threads_;
    std::vector<std::thread> workers_;
    const std::function<void(int)>* task_ = nullptr;
    std::atomic<std::uint64_t> generation_{0};
    std::atomic<int> pending_{0};
    std::atomic<bool> stop_{false};
};

}  // namespace demlab::dem
