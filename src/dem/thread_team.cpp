#include "dem/thread_team.hpp"

namespace demlab::dem {

namespace {
// Steps of a 10k-disk system last ~0.3 ms: spinning briefly before sleeping avoids a futex round
// trip per phase, while a long wait (between steps of a paused run) still sleeps.
constexpr int kSpinIterations = 20000;
}  // namespace

ThreadTeam::ThreadTeam(int threads) : threads_(threads < 1 ? 1 : threads) {
    for (int i = 1; i < threads_; ++i) workers_.emplace_back([this, i] { worker_loop(i); });
}

ThreadTeam::~ThreadTeam() {
    stop_.store(true);
    generation_.fetch_add(1);
    generation_.notify_all();
    for (auto& w : workers_) w.join();
}

void ThreadTeam::run(const std::function<void(int)>& task) {
    if (threads_ == 1) {
        task(0);
        return;
    }
    task_ = &task;
    pending_.store(threads_ - 1, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
    generation_.notify_all();
    task(0);
    for (int spin = 0; pending_.load(std::memory_order_acquire) != 0; ++spin) {
        if (spin > kSpinIterations) {
            int left = pending_.load(std::memory_order_acquire);
            if (left != 0) pending_.wait(left, std::memory_order_acquire);
        }
    }
}

void ThreadTeam::worker_loop(int index) {
    std::uint64_t seen = 0;
    for (;;) {
        std::uint64_t gen;
        for (int spin = 0; (gen = generation_.load(std::memory_order_acquire)) == seen; ++spin) {
            if (spin > kSpinIterations) generation_.wait(seen, std::memory_order_acquire);
        }
        seen = gen;
        if (stop_.load()) return;
        (*task_)(index);
        if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
    }
}

}  // namespace demlab::dem
