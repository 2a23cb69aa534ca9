#include "jobs/crash_record.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <iterator>

namespace demlab::server::jobs {
namespace {

constexpr const char* k_file = "crashed-jobs";
constexpr std::size_t k_id_max = 128;

// Fixed buffers: the handler may neither allocate nor lock.
char g_path[4096];
thread_local char t_job[k_id_max + 1];
constexpr int k_signals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
struct sigaction g_previous[std::size(k_signals)];  // a sanitizer's handler, or the default

extern "C" void on_fatal_signal(int sig) {
    const std::size_t n = ::strnlen(t_job, k_id_max);
    if (n > 0) {
        const int fd = ::open(g_path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (fd >= 0) {
            [[maybe_unused]] auto a = ::write(fd, t_job, n);
            [[maybe_unused]] auto b = ::write(fd, "\n", 1);
            ::fsync(fd);
            ::close(fd);
        }
    }
    // Hand the signal to whoever had it (a sanitizer reports, the default dumps core).
    for (std::size_t i = 0; i < std::size(k_signals); ++i)
        if (k_signals[i] == sig) ::sigaction(sig, &g_previous[i], nullptr);
    ::raise(sig);
}

}  // namespace

void install_crash_record(const std::filesystem::path& data_dir) {
    const std::string p = (data_dir / k_file).string();
    if (p.size() >= sizeof g_path) return;  // no record rather than a truncated path
    std::memcpy(g_path, p.c_str(), p.size() + 1);
    struct sigaction sa {};
    sa.sa_handler = on_fatal_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_NODEFER;
    static bool installed = false;
    if (installed) return;
    installed = true;
    for (std::size_t i = 0; i < std::size(k_signals); ++i)
        ::sigaction(k_signals[i], &sa, &g_previous[i]);
}

std::set<std::string> read_crash_record(const std::filesystem::path& data_dir) {
    std::set<std::string> out;
    std::ifstream in(data_dir / k_file);
    for (std::string line; std::getline(in, line);)
        if (!line.empty()) out.insert(line);
    return out;
}

void clear_crash_record(const std::filesystem::path& data_dir) {
    std::error_code ec;
    std::filesystem::remove(data_dir / k_file, ec);
}

CrashScope::CrashScope(const std::string& job_id) {
    const std::size_t n = std::min(job_id.size(), k_id_max);
    std::memcpy(t_job, job_id.data(), n);
    t_job[n] = '\0';
}

CrashScope::~CrashScope() { t_job[0] = '\0'; }

}  // namespace demlab::server::jobs
