#include "harness.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

namespace demlab::test {

namespace {

int connect_to(std::uint16_t port) {
    int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        ::close(fd);
        return -1;
    }
    return fd;
}

void send_all(int fd, const std::string& s) {
    std::size_t off = 0;
    while (off < s.size()) {
        ssize_t n = ::send(fd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
        if (n <= 0) return;
        off += static_cast<std::size_t>(n);
    }
}

std::string read_until_close(int fd, int timeout_ms) {
    std::string out;
    auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    char buf[65536];
    for (;;) {
        auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                        deadline - std::chrono::steady_clock::now())
                        .count();
        if (left <= 0) break;
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
        ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) break;
        out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
}

std::string lower(std::string s) {
    for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

Reply parse_reply(const std::string& raw) {
    Reply r;
    auto end = raw.find("\r\n\r\n");
    if (end == std::string::npos || raw.size() < 12) return r;
    r.status = std::atoi(raw.substr(9, 3).c_str());
    std::istringstream head(raw.substr(0, end));
    std::string line;
    std::getline(head, line);
    while (std::getline(head, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        auto c = line.find(':');
        if (c == std::string::npos) continue;
        std::string v = line.substr(c + 1);
        v.erase(0, v.find_first_not_of(' '));
        r.headers[lower(line.substr(0, c))] = v;
    }
    r.body = raw.substr(end + 4);
    return r;
}

}  // namespace

Reply http(std::uint16_t port, const std::string& method, const std::string& target,
           const std::string& body, std::map<std::string, std::string> headers, int timeout_ms) {
    int fd = connect_to(port);
    if (fd < 0) return {};
    std::string req =
        method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n";
    if (!body.empty() && !headers.count("Content-Type"))
        headers["Content-Type"] = "application/json";
    for (const auto& [k, v] : headers) req += k + ": " + v + "\r\n";
    if (!body.empty() || method == "POST")
        req += "Content-Length: " + std::to_string(body.size()) + "\r\n";
    req += "\r\n" + body;
    send_all(fd, req);
    std::string raw = read_until_close(fd, timeout_ms);
    ::close(fd);
    return parse_reply(raw);
}

std::string raw_exchange(std::uint16_t port, const std::string& bytes, int timeout_ms) {
    int fd = connect_to(port);
    if (fd < 0) return {};
    send_all(fd, bytes);
    std::string out = read_until_close(fd, timeout_ms);
    ::close(fd);
    return out;
}

std::string read_events(std::uint16_t port, const std::string& target,
                        const std::string& last_event_id, int timeout_ms,
                        const std::string& token) {
    int fd = connect_to(port);
    if (fd < 0) return {};
    std::string req = "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n";
    if (!last_event_id.empty()) req += "Last-Event-ID: " + last_event_id + "\r\n";
    if (!token.empty()) req += "Authorization: Bearer " + token + "\r\n";
    req += "\r\n";
    send_all(fd, req);
    std::string out = read_until_close(fd, timeout_ms);
    ::close(fd);
    return out;
}

Daemon::Daemon(std::filesystem::path data_dir, std::vector<std::string> args)
    : data_(std::move(data_dir)), args_(std::move(args)) {}

Daemon::~Daemon() {
    if (pid_ > 0) kill9();
}

bool Daemon::start(int timeout_ms) {
    std::filesystem::create_directories(data_);
    std::filesystem::remove(data_ / "demlabd.port");
    std::vector<std::string> argv = {DEMLABD_PATH, "--data", data_.string(), "--port", "0"};
    argv.insert(argv.end(), args_.begin(), args_.end());
    pid_ = ::fork();
    if (pid_ == 0) {
        int log = ::open((data_ / "daemon.log").c_str(), O_CREAT | O_WRONLY | O_APPEND, 0644);
        ::dup2(log, 1);
        ::dup2(log, 2);
        std::vector<char*> cargv;
        for (auto& a : argv) cargv.push_back(a.data());
        cargv.push_back(nullptr);
        ::execv(cargv[0], cargv.data());
        ::_exit(127);
    }
    auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < deadline) {
        std::ifstream in(data_ / "demlabd.port");
        int p = 0;
        if (in >> p && p > 0) {
            port_ = static_cast<std::uint16_t>(p);
            return true;
        }
        int st = 0;
        if (::waitpid(pid_, &st, WNOHANG) == pid_) {
            pid_ = -1;
            return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
}

int Daemon::terminate(int timeout_ms) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    const int st = wait_exit(timeout_ms);
    if (st < 0) kill9();
    return st;
}

int Daemon::wait_exit(int timeout_ms) {
    if (pid_ <= 0) return -1;
    auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < deadline) {
        int st = 0;
        if (::waitpid(pid_, &st, WNOHANG) == pid_) {
            pid_ = -1;
            return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
}

std::int64_t Daemon::rss_bytes() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("VmRSS:", 0) == 0) return std::atoll(line.c_str() + 6) * 1024;
    return 0;
}

void Daemon::kill9() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    int st = 0;
    ::waitpid(pid_, &st, 0);
    pid_ = -1;
}

std::string Daemon::log() const {
    std::ifstream in(data_ / "daemon.log");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::pair<int, std::string> run_command(const std::string& cmd) {
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) return {-1, ""};
    std::string out;
    char buf[4096];
    while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
    int st = ::pclose(p);
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

std::string wait_state(std::uint16_t port, const std::string& id,
                       const std::vector<std::string>& states, int timeout_ms,
                       const std::string& token) {
    auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    std::string last;
    std::map<std::string, std::string> h;
    if (!token.empty()) h["Authorization"] = "Bearer " + token;
    while (std::chrono::steady_clock::now() < deadline) {
        auto r = http(port, "GET", "/v1/jobs/" + id, "", h);
        if (r.status == 200) {
            last = r.json().value("state", "");
            if (std::find(states.begin(), states.end(), last) != states.end()) return last;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return last;
}

}  // namespace demlab::test
