#pragma once
// Integration harness: spawns the real demlabd binary on 127.0.0.1 --port 0 with a temp data
// directory and talks to it over plain sockets (so tests can also misbehave on purpose).
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace demlab::test {

struct Reply {
    int status = 0;
    std::map<std::string, std::string> headers;  ///< lower-case names
    std::string body;
    nlohmann::json json() const { return nlohmann::json::parse(body, nullptr, false); }
    std::string header(const std::string& n) const {
        auto it = headers.find(n);
        return it == headers.end() ? "" : it->second;
    }
};

/// One request on a fresh connection ("Connection: close"). status 0 = transport failure.
Reply http(std::uint16_t port, const std::string& method, const std::string& target,
           const std::string& body = {}, std::map<std::string, std::string> headers = {},
           int timeout_ms = 15000);

/// Sends `bytes` (optionally pausing `stall_ms` before closing our side) and returns all the
/// server sent until it closed or `timeout_ms` passed.
std::string raw_exchange(std::uint16_t port, const std::string& bytes, int timeout_ms);

/// Reads an SSE stream until it closes or `timeout_ms`; returns the raw text.
std::string read_events(std::uint16_t port, const std::string& target,
                        const std::string& last_event_id, int timeout_ms,
                        const std::string& token = {});

class Daemon {
  public:
    Daemon(std::filesystem::path data_dir, std::vector<std::string> args);
    ~Daemon();
    /// Starts demlabd and waits until it has written its port file. Returns false on failure.
    bool start(int timeout_ms = 20000);
    /// SIGTERM and wait; returns the exit status (or -1).
    int terminate(int timeout_ms = 30000);
    /// SIGKILL and reap.
    void kill9();
    /// Waits for the daemon to exit by itself (a crash); its exit status as terminate() gives
    /// it, or -1 when it is still running at the timeout.
    int wait_exit(int timeout_ms);
    bool running() const { return pid_ > 0; }
    pid_t pid() const { return pid_; }
    /// The daemon's resident set (VmRSS) in bytes, 0 if it cannot be read.
    std::int64_t rss_bytes() const;
    std::uint16_t port() const { return port_; }
    std::string log() const;
    const std::filesystem::path& data() const { return data_; }

  private:
    std::filesystem::path data_;
    std::vector<std::string> args_;
    pid_t pid_ = -1;
    std::uint16_t port_ = 0;
};

/// Runs a command line (via /bin/sh) and returns {exit status, stdout}.
std::pair<int, std::string> run_command(const std::string& cmd);

/// Polls GET /v1/jobs/{id} until its state is one of `states` or the timeout passes.
std::string wait_state(std::uint16_t port, const std::string& id,
                       const std::vector<std::string>& states, int timeout_ms,
                       const std::string& token = {});

}  // namespace demlab::test
