// demlab-loadgen: N concurrent keep-alive HTTP/1.1 connections against demlabd, reporting
// latency percentiles and throughput. Standalone (POSIX sockets only).
//
//   demlab-loadgen PORT MODE CLIENTS REQUESTS_PER_CLIENT [ARG [RATE]]
//   MODE submit : POST /v1/jobs with distinct tiny specs (ARG: seed offset)
//        get    : GET ARG (a path, e.g. /v1/jobs/ID or
//        /v1/results/ID/data/profiles/sigma21?rows=0:50) list   : GET /v1/jobs?limit=50
// RATE > 0: open loop. The clients together send RATE requests/s on a fixed schedule (each its
// own share, staggered), and a latency is counted from the request's scheduled time, so a slow
// reply also charges the requests it held up (no coordinated omission). Without it each client
// sends its next request when the last reply arrives (closed loop: latency ~ clients/throughput).
// Prints one line: mode clients requests ok errors throughput_per_s p50_ms p99_ms max_ms; and the
// first submitted job id on stderr when MODE=submit.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace {

int connect_to(int port) {
    int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        ::close(fd);
        return -1;
    }
    return fd;
}

/// Sends one request and reads one response (Content-Length framed). Returns status or -1.
int exchange(int fd, const std::string& req, std::string& buf, std::string* body_out) {
    std::size_t off = 0;
    while (off < req.size()) {
        ssize_t n = ::send(fd, req.data() + off, req.size() - off, MSG_NOSIGNAL);
        if (n <= 0) return -1;
        off += static_cast<std::size_t>(n);
    }
    char tmp[65536];
    for (;;) {
        auto end = buf.find("\r\n\r\n");
        if (end != std::string::npos) {
            std::size_t len = 0;
            auto cl = buf.find("Content-Length: ");
            if (cl != std::string::npos && cl < end)
                len = std::strtoul(buf.c_str() + cl + 16, nullptr, 10);
            while (buf.size() < end + 4 + len) {
                ssize_t n = ::recv(fd, tmp, sizeof tmp, 0);
                if (n <= 0) return -1;
                buf.append(tmp, static_cast<std::size_t>(n));
            }
            int status = std::atoi(buf.c_str() + 9);
            if (body_out) *body_out = buf.substr(end + 4, len);
            buf.erase(0, end + 4 + len);
            return status;
        }
        ssize_t n = ::recv(fd, tmp, sizeof tmp, 0);
        if (n <= 0) return -1;
        buf.append(tmp, static_cast<std::size_t>(n));
    }
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 5) {
        std::fprintf(stderr, "usage: %s PORT submit|get|list CLIENTS REQUESTS [ARG]\n", argv[0]);
        return 2;
    }
    int port = std::atoi(argv[1]);
    std::string mode = argv[2];
    int clients = std::atoi(argv[3]);
    int per = std::atoi(argv[4]);
    std::string arg = argc > 5 ? argv[5] : "";
    const double rate = argc > 6 ? std::atof(argv[6]) : 0.0;
    // Open loop: client c's request i is due at (i + c / clients) * clients / rate.
    const double period_s = rate > 0.0 ? clients / rate : 0.0;
    long seed0 = mode == "submit" && !arg.empty() ? std::atol(arg.c_str()) : 1000000;
    std::vector<std::vector<double>> lat(static_cast<std::size_t>(clients));
    std::atomic<int> ok{0}, errors{0};
    std::mutex first_mu;
    std::string first_id;
    auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> th;
    for (int c = 0; c < clients; ++c) {
        th.emplace_back([&, c] {
            int fd = connect_to(port);
            if (fd < 0) {
                errors += per;
                return;
            }
            std::string buf, body;
            for (int i = 0; i < per; ++i) {
                std::string req;
                if (mode == "submit") {
                    long seed = seed0 + static_cast<long>(c) * per + i;
                    std::string spec =
                        "{\"schema_version\":1,\"series\":\"III\",\"seed\":" +
                        std::to_string(seed) +
                        ",\"assembly\":{\"generate\":{\"particles\":64}},\"loading\":"
                        "{\"gamma_max\":0.002,\"n\":8,\"phi\":0.0,\"rate\":{"
                        "\"inertial_number\":0.001}},\"outputs\":{\"profile_interval\":"
                        "0.001,\"timeseries_interval\":0.0005,\"slices\":8}}";
                    req =
                        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                        "Content-Length: " +
                        std::to_string(spec.size()) + "\r\n\r\n" + spec;
                } else {
                    std::string target = mode == "list" ? "/v1/jobs?limit=50" : arg;
                    req = "GET " + target + " HTTP/1.1\r\nHost: x\r\n\r\n";
                }
                auto a = std::chrono::steady_clock::now();
                if (rate > 0.0) {
                    a = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(
                                     (i + static_cast<double>(c) / clients) * period_s));
                    std::this_thread::sleep_until(a);
                }
                int st =
                    exchange(fd, req, buf, mode == "submit" && c == 0 && i == 0 ? &body : nullptr);
                double ms =
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a)
                        .count();
                if (st >= 200 && st < 300) {
                    ++ok;
                    lat[static_cast<std::size_t>(c)].push_back(ms);
                } else {
                    ++errors;
                    if (st < 0) break;
                }
                if (!body.empty()) {
                    auto p = body.find("\"id\":\"");
                    std::lock_guard lk(first_mu);
                    if (p != std::string::npos)
                        first_id = body.substr(p + 6, body.find('"', p + 6) - p - 6);
                    body.clear();
                }
            }
            ::close(fd);
        });
    }
    for (auto& t : th) t.join();
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<double> all;
    for (auto& v : lat) all.insert(all.end(), v.begin(), v.end());
    std::sort(all.begin(), all.end());
    auto pct = [&](double q) {
        return all.empty()
                   ? 0.0
                   : all[std::min(all.size() - 1, static_cast<std::size_t>(q * all.size()))];
    };
    std::printf(
        "%-7s clients=%d requests=%d%s ok=%d errors=%d throughput=%.0f/s p50=%.3fms p99=%.3fms "
        "max=%.3fms\n",
        mode.c_str(), clients, clients * per,
        rate > 0.0 ? (" offered=" + std::to_string(static_cast<long>(rate)) + "/s").c_str() : "",
        ok.load(), errors.load(), ok / secs, pct(0.50), pct(0.99), all.empty() ? 0.0 : all.back());
    if (!first_id.empty()) std::fprintf(stderr, "first_id=%s\n", first_id.c_str());
    return errors.load() == 0 ? 0 : 1;
}
