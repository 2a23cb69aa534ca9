#include "dem/thread_team.hpp"

#include <chrono>
#include <thread>

namespace demlab::dem {

namespace {
// A phase of a 10k-disk step lasts ~0.1 ms, and the threads finish it up to tens of microseconds
// apart. Spinning for up to half a millisecond before sleeping keeps the futex round trip (tens
// of microseconds on a virtual machine) out of the step, while a long wait (between the steps of
// a paused run) still sleeps.
constexpr auto kSpinFor = std::chrono::microseconds(500);
constexpr auto kSpinAlone = std::chrono::microseconds(20);

/// Tells the core that this is a spin-wait, so that a hyperthread sibling (the two vCPUs of a
/// virtual machine may be one core) keeps the execution units: a bare load loop slowed the
/// working thread by a quarter.
inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    asm volatile("yield");
#endif
}

/// Spins until done() or kSpinFor has passed; true if done() came true.
template <class Done>
bool spin_until(Done&& done) {
    const auto start = std::chrono::steady_clock::now();
    for (;;) {
        for (int k = 0; k < 64; ++k) {
            if (done()) return true;
            cpu_relax();
        }
        const auto waited = std::chrono::steady_clock::now() - start;
        if (waited > kSpinFor) return done();
        // More threads than free cores (several jobs at once, or a team larger than the
        // machine): past a short wait, let the thread being waited for have this core.
        if (waited > kSpinAlone) std::this_thread::yield();
    }
}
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
    auto all_done = [this] { return pending_.load(std::memory_order_acquire) == 0; };
    if (spin_until(all_done)) return;
    for (int left; (left = pending_.load(std::memory_order_acquire)) != 0;) {
        pending_.wait(left, std::memory_order_acquire);
    }
}

void ThreadTeam::worker_loop(int index) {
    std::uint64_t seen = 0;
    for (;;) {
        auto started = [&] { return generation_.load(std::memory_order_acquire) != seen; };
        if (!spin_until(started)) {
            while (!started()) generation_.wait(seen, std::memory_order_acquire);
        }
        seen = generation_.load(std::memory_order_acquire);
        if (stop_.load()) return;
        (*task_)(index);
        if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
    }
}

}  // namespace demlab::dem
