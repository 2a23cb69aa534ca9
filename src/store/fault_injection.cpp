#include "store/fault_injection.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <mutex>

namespace demlab::store {

namespace {
std::atomic<bool> armed{false};
std::mutex plan_mutex;
FaultPlan plan;  // under plan_mutex
std::atomic<int> commits{0};
}  // namespace

void arm_faults(const FaultPlan& p) {
    std::lock_guard lock(plan_mutex);
    plan = p;
    commits = 0;
    armed = p.kill_in_journalled_commit > 0 || !p.kill_in_copy_matching.empty();
}

FaultPlan kill_in_flush(const std::string& point) {
    FaultPlan p;
    p.kill_in_journalled_commit = std::atoi(point.c_str());
    p.early = point.find(":early") != std::string::npos;
    return p;
}

FaultPlan faults_from_environment() {
    FaultPlan p;
    if (const char* flush = std::getenv("DEMLAB_FAULT_KILL_IN_FLUSH"); flush && *flush)
        p = kill_in_flush(flush);
    if (const char* copy = std::getenv("DEMLAB_FAULT_KILL_IN_COPY"); copy && *copy)
        p.kill_in_copy_matching = copy;
    return p;
}

namespace fault {

int kill_point_in_commit(std::size_t writes) {
    if (!armed.load(std::memory_order_relaxed)) return -2;
    std::lock_guard lock(plan_mutex);
    if (plan.kill_in_journalled_commit <= 0 || ++commits != plan.kill_in_journalled_commit)
        return -2;
    return plan.early ? -1 : static_cast<int>((writes + 1) / 2);
}

bool kill_in_copy(const std::string& target_file_name) {
    if (!armed.load(std::memory_order_relaxed)) return false;
    std::lock_guard lock(plan_mutex);
    return !plan.kill_in_copy_matching.empty() &&
           target_file_name.find(plan.kill_in_copy_matching) != std::string::npos;
}

}  // namespace fault
}  // namespace demlab::store
