// Hostile and heavy clients against the real daemon: bad input of every kind, slow clients,
// tokens and ownership, path traversal, 50 concurrent clients. The daemon must stay up.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>
#include <thread>

#include "harness.hpp"
#include "test_util.hpp"

using namespace demlab::test;
using nlohmann::json;

namespace {

void expect_problem(const Reply& r, int status, const std::string& code) {
    EXPECT_EQ(r.status, status) << r.body;
    EXPECT_EQ(r.header("content-type"), "application/problem+json") << r.body;
    auto j = r.json();
    ASSERT_TRUE(j.is_object()) << r.body;
    EXPECT_EQ(j.value("code", ""), code);
    EXPECT_EQ(r.body.find("/tmp"), std::string::npos) << "server path leaked: " << r.body;
}

Reply from_raw(const std::string& raw) {
    Reply r;
    auto end = raw.find("\r\n\r\n");
    if (raw.size() < 12 || end == std::string::npos) return r;
    r.status = std::atoi(raw.substr(9, 3).c_str());
    const std::string key = "Content-Type: ";
    auto ct = raw.find(key);
    if (ct != std::string::npos && ct < end) {
        auto stop = raw.find('\r', ct);
        r.headers["content-type"] = std::string(raw.begin() + static_cast<long>(ct + key.size()),
                                                raw.begin() + static_cast<long>(stop));
    }
    r.body = raw.substr(end + 4);
    return r;
}

std::vector<std::string> base_args() {
    return {"--runner",          "fake", "--fake-steps",      "3",    "--fake-step-ms", "5",
            "--workers",         "2",    "--max-body",        "4096", "--max-header",   "2048",
            "--read-timeout-ms", "600",  "--idle-timeout-ms", "2000"};
}

}  // namespace

TEST(ServiceRobustness, BadRequestsGetProblemsAndTheDaemonStaysUp) {
    TempDir d;
    Daemon dm(d.path(), base_args());
    ASSERT_TRUE(dm.start()) << dm.log();
    auto port = dm.port();
    expect_problem(http(port, "POST", "/v1/jobs", "{\"series\": "), 400, "demlab.request.001");
    expect_problem(http(port, "POST", "/v1/jobs", "[1,2,3]"), 422, "demlab.validation.101");
    auto health = http(port, "GET", "/v1/health").json();
    if (health["spec_validation"] == "demlab::spec") {
        auto r = http(port, "POST", "/v1/jobs", R"({"series": 42, "n": -1})");
        EXPECT_EQ(r.status, 422) << r.body;
        EXPECT_EQ(r.header("content-type"), "application/problem+json");
        EXPECT_TRUE(r.json()["errors"].is_array());
    }
    // Oversized body: Content-Length over --max-body.
    std::string big(8192, ' ');
    big[0] = '{';
    big[big.size() - 1] = '}';
    expect_problem(http(port, "POST", "/v1/jobs", big), 413, "demlab.request.003");
    // Oversized header.
    expect_problem(http(port, "GET", "/v1/jobs", "", {{"X-Junk", std::string(4096, 'a')}}), 431,
                   "demlab.request.008");
    // A slow client sends half a header and stalls: 408, then the connection is dropped.
    auto t0 = std::chrono::steady_clock::now();
    std::string raw = raw_exchange(port, "GET /v1/jobs HTTP/1.1\r\nHost: x\r\nX-Half", 5000);
    auto dt = std::chrono::steady_clock::now() - t0;
    expect_problem(from_raw(raw), 408, "demlab.request.007");
    EXPECT_LT(dt, std::chrono::milliseconds(4000)) << "connection not dropped";
    // A slow body (declared 100 bytes, sends 10) also times out.
    raw = raw_exchange(
        port, "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n{\"a\": 1, ", 5000);
    expect_problem(from_raw(raw), 408, "demlab.request.007");
    // Garbage that is not HTTP.
    raw = raw_exchange(port, "\x01\x02 hello\r\n\r\n", 3000);
    expect_problem(from_raw(raw), 400, "demlab.request.010");
    // Unknown routes, methods.
    expect_problem(http(port, "GET", "/v2/jobs"), 404, "demlab.resource.001");
    expect_problem(http(port, "PATCH", "/v1/jobs/x"), 405, "demlab.request.005");
    // Still healthy.
    EXPECT_EQ(http(port, "GET", "/v1/health").status, 200);
    EXPECT_EQ(http(port, "POST", "/v1/jobs", tiny_spec(1).dump()).status, 202);
    auto m = http(port, "GET", "/v1/metrics");
    EXPECT_EQ(m.status, 200);
    EXPECT_NE(m.body.find("demlab_jobs{state="), std::string::npos);
    // The submission's commit is in the catalog histograms (reported after its 202, so the
    // scrape may come first: a later one sees it).
    bool counted = false;
    for (int i = 0; i < 100 && !counted; ++i) {
        const std::string body = http(port, "GET", "/v1/metrics").body;
        counted = body.find("demlab_catalog_commit_wait_seconds_count 0\n") == std::string::npos &&
                  body.find("demlab_catalog_commit_wait_seconds_count ") != std::string::npos;
        if (!counted) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_TRUE(counted) << http(port, "GET", "/v1/metrics").body;
    EXPECT_EQ(dm.terminate(), 0) << dm.log();
}

// Input that crashed the daemon or reached its catch-all 500 (issue 26 items 1-4): a body nested
// 60,000 levels deep (dump() recursed until SIGSEGV), response splitting through a query value
// copied into Link, numbers beyond a double, invalid UTF-8 in paths, a problem echoing the whole
// body back.
TEST(ServiceRobustness, HostileBodiesPathsAndQueriesGetFourHundreds) {
    TempDir d;
    auto args = base_args();
    for (std::size_t i = 0; i < args.size(); ++i)
        if (args[i] == "--max-body") args[i + 1] = "400000";
    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    auto port = dm.port();
    const std::string deep = std::string(60000, '[') + std::string(60000, ']');
    expect_problem(http(port, "POST", "/v1/jobs", deep), 400, "demlab.request.001");
    json with_deep_label = tiny_spec(1);
    const std::string text = with_deep_label.dump();
    const std::string label_deep = text.substr(0, text.size() - 1) +
                                   ",\"label\":" + std::string(200, '[') + std::string(200, ']') +
                                   "}";
    expect_problem(http(port, "POST", "/v1/jobs", label_deep), 400, "demlab.request.001");
    for (const char* number : {"1e400", "-1e400", "1E+999999999999"}) {
        json spec = tiny_spec(1);
        std::string body = spec.dump();
        body = body.substr(0, body.size() - 1) + ",\"seed\":" + number + "}";
        expect_problem(http(port, "POST", "/v1/jobs", body), 400, "demlab.request.001");
    }
    // Decoded CR/LF never reaches a header; a path that is not UTF-8 is a bad target.
    for (int k = 0; k < 3; ++k) {
        json labelled = tiny_spec(k + 1);
        labelled["label"] = "a b&c";  // the filter's value goes back, encoded, in Link
        EXPECT_EQ(http(port, "POST", "/v1/jobs", labelled.dump()).status, 202);
    }
    auto split = http(port, "GET", "/v1/jobs?limit=1&x=%0d%0aSet-Cookie:%20pwn=1");
    EXPECT_EQ(split.status, 400) << split.body;
    EXPECT_TRUE(split.header("set-cookie").empty());
    auto paged = http(port, "GET", "/v1/jobs?limit=1&label=a%20b%26c");
    EXPECT_EQ(paged.status, 200) << paged.body;
    const std::string link = paged.header("link");
    EXPECT_NE(link.find("label=a%20b%26c"), std::string::npos) << link;
    for (const char* path : {"/v1/jobs/%ff%fe", "/assets/%c0%ae%c0%ae/etc/passwd", "/v1/jobs/%00"})
        expect_problem(http(port, "GET", path), 400, "demlab.request.010");
    // A 300 KB string comes back cut, not whole.
    json huge = tiny_spec(1);
    huge["series"] = std::string(300000, 'x');
    auto echoed = http(port, "POST", "/v1/jobs", huge.dump());
    EXPECT_EQ(echoed.status, 422);
    EXPECT_LT(echoed.body.size(), 20000u);
    EXPECT_EQ(http(port, "GET", "/v1/health").status, 200);
    EXPECT_EQ(dm.terminate(), 0) << dm.log();
}

TEST(ServiceRobustness, TokensOwnershipAndQuickstartBindRule) {
    TempDir d;
    // Quickstart (no users) refuses a non-loopback address.
    Daemon open(d.path(), {"--runner", "fake", "--address", "0.0.0.0"});
    EXPECT_FALSE(open.start(5000));
    auto add = [&](const std::string& name, bool admin) {
        auto [rc, out] =
            run_command(std::string(DEMLABD_PATH) + " --data " + d.path().string() + " user add " +
                        name + (admin ? " --admin" : "") + " 2>/dev/null");
        EXPECT_EQ(rc, 0);
        return out.substr(0, out.find('\n'));
    };
    std::string alice = add("alice", false), bob = add("bob", false), root = add("root", true);
    EXPECT_EQ(alice.size(), 64u);
    Daemon dm(d.path(), base_args());
    ASSERT_TRUE(dm.start()) << dm.log();
    auto port = dm.port();
    auto as = [](const std::string& t) {
        return std::map<std::string, std::string>{{"Authorization", "Bearer " + t}};
    };
    expect_problem(http(port, "GET", "/v1/jobs"), 401, "demlab.auth.001");
    expect_problem(http(port, "GET", "/v1/jobs", "", as("0000")), 401, "demlab.auth.002");
    auto sub = http(port, "POST", "/v1/jobs", tiny_spec(1).dump(), as(alice));
    ASSERT_EQ(sub.status, 202);
    std::string id = sub.json()["id"];
    EXPECT_EQ(http(port, "GET", "/v1/jobs/" + id, "", as(bob)).json()["owner"], "alice");
    expect_problem(http(port, "DELETE", "/v1/jobs/" + id, "", as(bob)), 403, "demlab.auth.003");
    auto [rc, out] = run_command(std::string(DEMLABD_PATH) + " --data " + d.path().string() +
                                 " user revoke alice 2>/dev/null");
    EXPECT_EQ(rc, 0);
    expect_problem(http(port, "GET", "/v1/jobs", "", as(alice)), 401, "demlab.auth.002");
    auto [rc2, list] =
        run_command(std::string(DEMLABD_PATH) + " --data " + d.path().string() + " user list");
    EXPECT_NE(list.find("alice\tuser"), std::string::npos);
    EXPECT_NE(list.find("root\tadmin"), std::string::npos);
    EXPECT_EQ(list.find(alice), std::string::npos) << "token stored or printed in clear";
    auto st = wait_state(port, id, {"succeeded"}, 10000, root);
    EXPECT_EQ(st, "succeeded");
    // Dataset paths are validated: traversal is refused, whatever the encoding. (A leading '/' is
    // h5py's absolute form of a path inside the payload, not a file path.)
    for (const char* p :
         {"../catalog.sqlite", "%2e%2e/%2e%2e/etc/passwd", "a/../../x", "/x/%2e%2e/%2e%2e/y"}) {
        auto r = http(port, "GET", "/v1/results/" + id + "/data/" + std::string(p), "", as(root));
        EXPECT_TRUE(r.status == 400 || r.status == 404) << p << " -> " << r.status;
        EXPECT_EQ(r.header("content-type"), "application/problem+json") << p;
    }
    EXPECT_EQ(dm.terminate(), 0);
}

// Tokens that expire, and self-service rotation: the rotated token replaces the old one at once
// and lasts the lifetime the admin gave; quickstart mode has no token to rotate.
TEST(ServiceRobustness, TokensExpireAndRotateThemselves) {
    TempDir d;
    {
        Daemon quick(d.path(), base_args());
        ASSERT_TRUE(quick.start()) << quick.log();
        expect_problem(http(quick.port(), "POST", "/v1/tokens/rotate"), 409, "demlab.resource.002");
        EXPECT_NE(quick.log().find("single_user"), std::string::npos) << quick.log();
        EXPECT_EQ(quick.terminate(), 0);
    }
    auto add = [&](const std::string& name, const std::string& extra) {
        auto [rc, out] = run_command(std::string(DEMLABD_PATH) + " --data " + d.path().string() +
                                     " user add " + name + extra + " 2>/dev/null");
        EXPECT_EQ(rc, 0) << out;
        return out.substr(0, out.find('\n'));
    };
    // 1e-4 days = 8.6 s: long enough to use under the sanitizers, short enough to see expire.
    const std::string brief = add("brief", " --expires-in-days 1e-4");
    const std::string lasting = add("lasting", "");
    Daemon dm(d.path(), base_args());
    ASSERT_TRUE(dm.start()) << dm.log();
    const auto port = dm.port();
    auto as = [](const std::string& t) {
        return std::map<std::string, std::string>{{"Authorization", "Bearer " + t}};
    };
    EXPECT_EQ(http(port, "GET", "/v1/jobs", "", as(brief)).status, 200);
    const auto rotated = http(port, "POST", "/v1/tokens/rotate", "", as(lasting));
    ASSERT_EQ(rotated.status, 200) << rotated.body;
    EXPECT_EQ(rotated.header("cache-control"), "no-store");
    const std::string fresh = rotated.json()["token"];
    EXPECT_EQ(fresh.size(), 64u);
    EXPECT_TRUE(rotated.json()["expires_at"].is_null());
    expect_problem(http(port, "GET", "/v1/jobs", "", as(lasting)), 401, "demlab.auth.002");
    EXPECT_EQ(http(port, "GET", "/v1/jobs", "", as(fresh)).status, 200);
    // The brief token's rotation gets another 8.6 s; the token it replaced stops at once.
    const auto renewed = http(port, "POST", "/v1/tokens/rotate", "", as(brief));
    ASSERT_EQ(renewed.status, 200) << renewed.body;
    EXPECT_TRUE(renewed.json()["expires_at"].is_string()) << renewed.body;
    const std::string renewed_token = renewed.json()["token"];
    expect_problem(http(port, "GET", "/v1/jobs", "", as(brief)), 401, "demlab.auth.002");
    // The CLI: `demlab token rotate` prints the new token.
    auto [rc, out] = run_command(std::string(DEMLAB_CLI_PATH) +
                                 " --server http://127.0.0.1:" + std::to_string(port) +
                                 " --token " + fresh + " token rotate 2>/dev/null");
    EXPECT_EQ(rc, 0) << out;
    EXPECT_EQ(out.size(), 65u) << out;
    EXPECT_EQ(http(port, "GET", "/v1/jobs", "", as(out.substr(0, 64))).status, 200);
    std::this_thread::sleep_for(std::chrono::milliseconds(9000));
    const auto late = http(port, "GET", "/v1/jobs", "", as(renewed_token));
    expect_problem(late, 401, "demlab.auth.002");
    EXPECT_NE(late.json()["detail"].get<std::string>().find("expired at"), std::string::npos)
        << late.body;
    EXPECT_EQ(dm.terminate(), 0);
}

// The CLI over https:// through a TLS-terminating proxy (tests/service/tls_relay.py, as
// docs/operations.md recommends): the server's certificate is verified against --cacert (or
// DEMLAB_CACERT) and its name against the URL's host; without the CA, or under another name, the
// CLI refuses to talk (exit 3) and the token never leaves it. The event stream works over TLS.
TEST(ServiceRobustness, CliSpeaksHttpsAndVerifiesTheServer) {
    TempDir d;
    const std::string dir = d.path().string();
    auto [gen_rc, gen_out] = run_command(
        "openssl req -x509 -newkey rsa:2048 -nodes -keyout " + dir + "/key.pem -out " + dir +
        "/cert.pem -days 2 -subj /CN=localhost -addext subjectAltName=DNS:localhost 2>&1");
    if (gen_rc != 0) GTEST_SKIP() << "no openssl command: " << gen_out;
    Daemon dm(d.path(), base_args());
    ASSERT_TRUE(dm.start()) << dm.log();
    // "echo $$; exec": the first line is the relay's pid, the second its port.
    const std::string relay_cmd = "echo $$; exec /usr/bin/python3 " +
                                  std::string(DEMLAB_SOURCE_DIR) + "/tests/service/tls_relay.py " +
                                  dir + "/cert.pem " + dir + "/key.pem " +
                                  std::to_string(dm.port());
    FILE* relay = ::popen(relay_cmd.c_str(), "r");
    ASSERT_NE(relay, nullptr);
    int relay_pid = 0, relay_port = 0;
    ASSERT_EQ(std::fscanf(relay, "%d port %d", &relay_pid, &relay_port), 2);
    const std::string cli =
        std::string(DEMLAB_CLI_PATH) + " --server https://localhost:" + std::to_string(relay_port);
    auto [rc, out] = run_command(cli + " --cacert " + dir + "/cert.pem list 2>&1");
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("LABEL"), std::string::npos) << out;
    auto [untrusted_rc, untrusted] = run_command(cli + " list 2>&1");
    EXPECT_EQ(untrusted_rc, 3) << untrusted;
    EXPECT_NE(untrusted.find("certificate verify failed"), std::string::npos) << untrusted;
    auto [wrong_rc, wrong] = run_command(
        std::string(DEMLAB_CLI_PATH) + " --server https://127.0.0.1:" + std::to_string(relay_port) +
        " --cacert " + dir + "/cert.pem list 2>&1");
    EXPECT_EQ(wrong_rc, 3) << "the certificate names localhost, not 127.0.0.1: " << wrong;
    {
        std::ofstream f(d.path() / "spec.json");
        f << tiny_spec(4).dump();
    }
    auto [wait_rc, waited] = run_command("DEMLAB_CACERT=" + dir + "/cert.pem " + cli + " submit " +
                                         dir + "/spec.json --wait 2>&1");
    EXPECT_EQ(wait_rc, 0) << waited;
    EXPECT_NE(waited.find("succeeded"), std::string::npos) << waited;
    ::kill(relay_pid, SIGTERM);
    ::pclose(relay);
    EXPECT_EQ(dm.terminate(), 0);
}

TEST(ServiceRobustness, FiftyConcurrentClientsSubmitAndQuery) {
    TempDir d;
    auto args = base_args();
    args.insert(args.end(), {"--handler-threads", "16", "--io-threads", "2"});
    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    std::atomic<int> errors{0}, ok{0};
    std::vector<std::thread> clients;
    for (int c = 0; c < 50; ++c) {
        clients.emplace_back([&, c] {
            for (int i = 0; i < 4; ++i) {
                std::string key = std::to_string(c * 100 + i) + "-key";
                auto r = http(dm.port(), "POST", "/v1/jobs", tiny_spec(c * 100 + i).dump(),
                              {{"Idempotency-Key", key}});
                if (r.status != 202) {
                    ++errors;
                    continue;
                }
                auto g = http(dm.port(), "GET", "/v1/jobs/" + r.json()["id"].get<std::string>());
                auto l = http(dm.port(), "GET", "/v1/jobs?limit=5&state=queued,running,succeeded");
                if (g.status != 200 || l.status != 200) {
                    ++errors;
                } else {
                    ++ok;
                }
            }
        });
    }
    for (auto& t : clients) t.join();
    EXPECT_EQ(errors.load(), 0);
    EXPECT_EQ(ok.load(), 200);
    auto all = http(dm.port(), "GET", "/v1/jobs?limit=1000").json();
    EXPECT_EQ(all["count"], 200);
    EXPECT_EQ(dm.terminate(), 0) << dm.log();
}

TEST(ServiceRobustness, SecondDaemonOnSameDataDirIsRefused) {
    TempDir d;
    Daemon a(d.path(), base_args());
    ASSERT_TRUE(a.start());
    Daemon b(d.path(), base_args());
    EXPECT_FALSE(b.start(3000));
    EXPECT_NE(a.log().find("another demlabd"), std::string::npos);
}

namespace {
// A TCP connection to the daemon from a chosen loopback source address (all of 127/8 is local,
// so 127.0.0.2 is "another client").
int connect_from(const char* source, std::uint16_t port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in src{};
    src.sin_family = AF_INET;
    ::inet_pton(AF_INET, source, &src.sin_addr);
    sockaddr_in dst{};
    dst.sin_family = AF_INET;
    dst.sin_port = htons(port);
    ::inet_pton(AF_INET, "127.0.0.1", &dst.sin_addr);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&src), sizeof src) != 0 ||
        ::connect(fd, reinterpret_cast<sockaddr*>(&dst), sizeof dst) != 0) {
        ::close(fd);
        return -1;
    }
    return fd;
}

// Reads what arrives within timeout_ms (until the peer closes, or a whole reply to one request
// when `one_reply`); returns it.
std::string read_some(int fd, int timeout_ms, bool one_reply) {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < deadline) {
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, 20) <= 0) continue;
        char buf[4096];
        const auto n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) break;
        out.append(buf, static_cast<std::size_t>(n));
        const auto head = out.find("\r\n\r\n");
        if (one_reply && head != std::string::npos) {
            const auto cl = out.find("Content-Length: ");
            if (cl != std::string::npos && out.size() >= head + 4 + std::stoul(out.substr(cl + 16)))
                break;
        }
    }
    return out;
}

void send_text(int fd, const std::string& s) {
    ASSERT_EQ(::send(fd, s.data(), s.size(), MSG_NOSIGNAL), static_cast<ssize_t>(s.size()));
}
}  // namespace

// A keep-alive connection whose second request stalls half-way is answered 408 and closed at the
// read timeout, not held for the idle timeout; one client address at its connection cap does not
// keep another client from being served; and request bodies in flight are bounded.
TEST(ServiceRobustness, SlowClientsAndGreedyAddressesDoNotHoldTheDaemon) {
    TempDir d;
    auto args = base_args();  // read timeout 600 ms
    for (std::size_t i = 0; i + 1 < args.size(); ++i) {
        if (args[i] == "--idle-timeout-ms") args[i + 1] = "20000";
        if (args[i] == "--max-body") args[i + 1] = "1048576";
    }
    args.insert(args.end(),
                {"--max-connections-per-address", "4", "--max-body-in-flight", "1048576"});
    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    const std::string health = "GET /v1/health HTTP/1.1\r\nHost: x\r\n\r\n";
    {
        // From an address of its own: its session may linger (the drain after the 408, up to
        // 500 ms) while the block below fills 127.0.0.1's cap, and it must not count there.
        const int fd = connect_from("127.0.0.3", dm.port());
        ASSERT_GE(fd, 0);
        send_text(fd, health);
        EXPECT_NE(read_some(fd, 3000, true).find("200 OK"), std::string::npos);
        send_text(fd, "GET /v1/health HTTP/1.1\r\nHo");  // the second request stalls
        const auto t0 = std::chrono::steady_clock::now();
        const std::string rest = read_some(fd, 10000, false);
        const double waited =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        EXPECT_NE(rest.find("408"), std::string::npos) << rest;
        EXPECT_LT(waited, 3.0) << "the stalled request held the connection for " << waited << " s";
        ::close(fd);
    }
    {
        std::vector<int> held;
        for (int i = 0; i < 4; ++i) {
            held.push_back(connect_from("127.0.0.1", dm.port()));
            send_text(held.back(), health);  // served, then idle on keep-alive
            EXPECT_NE(read_some(held.back(), 3000, true).find("200 OK"), std::string::npos);
        }
        const int fifth = connect_from("127.0.0.1", dm.port());
        send_text(fifth, health);
        EXPECT_NE(read_some(fifth, 3000, false).find("503"), std::string::npos);
        ::close(fifth);
        const int other = connect_from("127.0.0.2", dm.port());
        ASSERT_GE(other, 0);
        send_text(other, health);
        EXPECT_NE(read_some(other, 3000, true).find("200 OK"), std::string::npos)
            << "a client at its cap locked another address out";
        ::close(other);
        for (int fd : held) ::close(fd);
    }
    {
        // Two bodies announced at 600 KB each against a 1 MiB budget: the second waits its turn
        // with a 503 while the first is still arriving.
        const std::string head =
            "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
            "application/json\r\nContent-Length: 600000\r\n\r\n{";
        const int a = connect_from("127.0.0.3", dm.port());
        send_text(a, head);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        const int b = connect_from("127.0.0.4", dm.port());
        send_text(b, head);
        const std::string rb = read_some(b, 3000, false);
        EXPECT_NE(rb.find("503"), std::string::npos) << rb;
        EXPECT_NE(rb.find("Retry-After"), std::string::npos) << rb;
        ::close(a), ::close(b);
    }
    // A body of a million empty arrays is refused by count, not parsed into memory.
    std::string many = "{\"zz\":[";
    for (int i = 0; i < 200000; ++i) many += i ? ",[]" : "[]";
    many += "]}";
    const Reply big = http(dm.port(), "POST", "/v1/jobs", many);
    expect_problem(big, 413, "demlab.request.003");
    EXPECT_EQ(http(dm.port(), "GET", "/v1/health").status, 200);
}

// Work beyond the daemon's limits is refused before the 202, from the spec's own estimate; and a
// job that ends cancelled leaves no partial payload or checkpoint behind.
TEST(ServiceRobustness, LimitsAreJudgedBeforeTheJobQueuesAndEndedJobsLeaveNoFiles) {
    TempDir d;
    auto args = base_args();
    for (std::size_t i = 0; i + 1 < args.size(); ++i)
        if (args[i] == "--fake-steps") args[i + 1] = "400";  // 5 ms a step: 2 s a job
    args.insert(args.end(), {"--max-particles", "1000", "--max-payload-bytes", "2000000"});
    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    json big = tiny_spec(1);
    big["assembly"]["generate"]["particles"] = 2000;
    auto r = http(dm.port(), "POST", "/v1/jobs", big.dump());
    expect_problem(r, 422, "demlab.limits.002");
    EXPECT_EQ(r.json()["errors"][0]["pointer"], "/assembly/generate/particles") << r.body;
    json dense = tiny_spec(1);
    dense["outputs"]["profile_interval"] = 1e-5;  // ~50 MB of profiles over 0.05
    dense["outputs"]["slices"] = 64;
    dense["loading"]["gamma_max"] = 0.05;
    r = http(dm.port(), "POST", "/v1/jobs", dense.dump());
    expect_problem(r, 422, "demlab.limits.008");
    EXPECT_GT(r.json()["errors"][0]["estimate"].get<double>(), 2e6) << r.body;
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs").json()["items"].size(), 0u);  // nothing queued

    const Reply accepted = http(dm.port(), "POST", "/v1/jobs", tiny_spec(1).dump());
    ASSERT_EQ(accepted.status, 202) << accepted.body;
    const std::string id = accepted.json()["id"];
    ASSERT_EQ(wait_state(dm.port(), id, {"running"}, 10000), "running");
    const auto ckpt = d.path() / "checkpoints" / (id + ".ckpt");
    for (int i = 0; i < 200 && !std::filesystem::exists(ckpt); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_TRUE(std::filesystem::exists(ckpt)) << "the job never checkpointed";
    EXPECT_EQ(http(dm.port(), "DELETE", "/v1/jobs/" + id).status, 202);
    ASSERT_EQ(wait_state(dm.port(), id, {"cancelled"}, 10000), "cancelled");
    EXPECT_FALSE(std::filesystem::exists(ckpt)) << "a cancelled job kept its checkpoint";
    EXPECT_FALSE(std::filesystem::exists(d.path() / "payloads" / (id + ".h5.partial")));
}

// A generated corpus of 2,000+ bad requests of every kind the issue lists, against one daemon:
// every answer is a 4xx problem (or the connection closed on a malformed head), never a 5xx;
// the daemon still answers its health check and its RSS stays bounded.
TEST(ServiceRobustness, CorpusOfTwoThousandBadRequestsGetsNoFiveHundred) {
    TempDir d;
    auto args = base_args();
    for (std::size_t i = 0; i + 1 < args.size(); ++i)
        if (args[i] == "--max-body") args[i + 1] = "400000";
    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    const auto port = dm.port();
    std::mt19937 rng(2026);
    const std::string spec = tiny_spec(1).dump();
    const std::vector<std::string> fields = {"seed",     "series",   "label",
                                             "assembly", "loading",  "outputs",
                                             "numerics", "material", "schema_version"};
    const std::vector<std::string> numbers = {
        "1e400",  "-1e400", "1E+999999999", "NaN", "-1", "9007199254740993",
        "1e-400", "0x10",   ".5",           "01"};
    std::vector<std::pair<std::string, std::string>> corpus;  // {raw request, what}
    auto post = [](const std::string& body, const std::string& ctype = "application/json") {
        return "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Type: " + ctype +
               "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
    };
    auto get = [](const std::string& target) {
        return "GET " + target + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
    };
    for (int depth : {65, 100, 1000, 5000, 30000})
        for (const auto& f : fields) {
            const std::string nest = std::string(static_cast<std::size_t>(depth), '[') +
                                     std::string(static_cast<std::size_t>(depth), ']');
            corpus.push_back(
                {post(spec.substr(0, spec.size() - 1) + ",\"" + f + "\":" + nest + "}"),
                 "deep " + f});
        }
    for (const auto& n : numbers)
        for (const auto& f : fields)
            corpus.push_back(
                {post(spec.substr(0, spec.size() - 1) + ",\"" + f + "\":" + n + "}"), "number"});
    const std::vector<std::string> bad_utf8 = {
        "%ff", "%c0%ae", "%ed%a0%80", "%f8%88%80%80", "%e2%82", "%00", "%0d%0a", "%7f", "%c3%28"};
    const std::vector<std::string> prefixes = {"/v1/jobs/", "/v1/results/", "/assets/",
                                               "/v1/campaigns/", "/v1/results/x/data/"};
    for (const auto& p : prefixes)
        for (const auto& b : bad_utf8)
            for (int k = 0; k < 8; ++k)
                corpus.push_back(
                    {get(p + std::string(static_cast<std::size_t>(k), 'a') + b), "bad path"});
    for (const auto& b : bad_utf8)
        for (const std::string q : {"limit=1&x=", "cursor=", "state=", "label=", "owner="})
            for (int k = 0; k < 6; ++k)
                corpus.push_back(
                    {get("/v1/jobs?" + q + std::string(static_cast<std::size_t>(k), 'z') + b),
                     "bad query"});
    for (int k = 0; k < 300; ++k) {  // forged cursors and traversals
        std::string junk(8 + rng() % 40, 'x');
        for (auto& c : junk) c = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdef0123456789-_"[rng() % 44];
        corpus.push_back({get("/v1/jobs?cursor=" + junk), "forged cursor"});
        corpus.push_back({get("/v1/results/..%2f..%2f" + junk + "/payload"), "traversal"});
    }
    for (int k = 0; k < 200; ++k) {  // invalid UTF-8 and control characters inside bodies
        std::string s = spec;
        s.insert(s.size() - 1, ",\"label\":\"a\xff\xfe" + std::to_string(k) + "\"");
        corpus.push_back({post(s), "utf8 body"});
        corpus.push_back({post(std::string(1 + k % 50, '{')), "truncated"});
    }
    for (int k = 0; k < 100; ++k) {  // headers: CR/LF smuggling, oversized, wrong types
        corpus.push_back({"GET /v1/health HTTP/1.1\r\nHost: x\r\nX-A: b\rc\r\n\r\n", "bare CR"});
        corpus.push_back({post(spec, "text/plain"), "media type"});
        corpus.push_back(
            {"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n" +
                 std::string("ffffff\r\n") + std::string(100 + k, 'a'),
             "chunked"});
        corpus.push_back({"GET /v1/jobs HTTP/1.1\r\nHost: x\r\nX-Big: " +
                              std::string(4000 + 10 * k, 'h') + "\r\n\r\n",
                          "big header"});
    }
    ASSERT_GE(corpus.size(), 2000u);
    int fives = 0, closed = 0;
    for (const auto& [raw, what] : corpus) {
        const std::string reply = raw_exchange(port, raw, 5000);
        if (reply.size() < 12) {
            ++closed;
            continue;
        }
        const int status = std::atoi(reply.substr(9, 3).c_str());
        if (status >= 500) {
            ++fives;
            ADD_FAILURE() << what << " got " << reply.substr(0, 200);
        }
        EXPECT_GE(status, 400) << what << ": " << reply.substr(0, 200);
    }
    EXPECT_EQ(fives, 0);
    std::cout << "[ info     ] " << corpus.size() << " bad requests, " << closed
              << " closed without a reply, 0 5xx; daemon RSS " << dm.rss_bytes() / (1 << 20)
              << " MiB\n";
    EXPECT_EQ(http(port, "GET", "/v1/health").status, 200);
    EXPECT_LT(dm.rss_bytes(), std::int64_t(500) << 20);
}

// The stored-bytes quota counts what a user keeps and what a submission will add (its payload
// estimates): a campaign over the quota is refused with 429 before anything queues.
TEST(ServiceRobustness, StoredBytesQuotaCountsWhatASubmissionWillAdd) {
    TempDir d;
    auto args = base_args();
    args.insert(args.end(), {"--max-stored-bytes-per-user", "12000"});
    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    // One tiny job is ~8 KB by the estimate: one fits, a campaign of three does not.
    const Reply one = http(dm.port(), "POST", "/v1/jobs", tiny_spec(1).dump());
    ASSERT_EQ(one.status, 202) << one.body;
    const json campaign = {{"schema_version", 1},
                           {"campaign",
                            {{"name", "over quota"},
                             {"base", tiny_spec(2)},
                             {"sweep", {{"seed", {2, 3, 4}}}},
                             {"mode", "product"}}}};
    const Reply many = http(dm.port(), "POST", "/v1/jobs", campaign.dump());
    expect_problem(many, 429, "demlab.limits.005");
    EXPECT_GT(many.json()["adding"].get<double>(), 12000.0) << many.body;
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs").json()["items"].size(), 1u);
}

// A drain while event streams poll and requests arrive ends with exit status 0, round after
// round. The streams poll every millisecond, so at the drain the I/O threads are posting their
// polls to the handler pool. Work posted after the pool's join was never run, and destroying it
// (with the pool, after the io_context) ended sessions whose timers needed the io_context: a
// heap-use-after-free at exit under ASan, once in a CI run. The window is microseconds wide, so
// this test catches the defect only some of the time; a 50 ms pause put between the pool's join
// and the io_context's stop makes it fail by the second round.
TEST(ServiceRobustness, DrainWithOpenEventStreamsExitsCleanly) {
    TempDir d;
    const std::vector<std::string> args = {"--runner",       "fake", "--fake-steps",      "1000000",
                                           "--fake-step-ms", "5",    "--workers",         "1",
                                           "--sse-poll-ms",  "1",    "--handler-threads", "2"};
    std::string id;
    for (int round = 0; round < 6; ++round) {
        Daemon dm(d.path(), args);
        ASSERT_TRUE(dm.start()) << dm.log();
        if (id.empty()) {
            const Reply sub = http(dm.port(), "POST", "/v1/jobs", tiny_spec(1).dump());
            ASSERT_EQ(sub.status, 202) << sub.body;
            id = sub.json().value("id", "");
        }
        std::vector<int> streams;
        for (int i = 0; i < 16; ++i) {
            const int fd = connect_from("127.0.0.1", dm.port());
            ASSERT_GE(fd, 0);
            send_text(fd, "GET /v1/jobs/" + id + "/events HTTP/1.1\r\nHost: x\r\n\r\n");
            streams.push_back(fd);
        }
        const std::string head = read_some(streams.front(), 300, false);
        EXPECT_NE(head.find("text/event-stream"), std::string::npos) << head;
        std::atomic<bool> drained{false};
        std::thread requests([&] {
            while (!drained && http(dm.port(), "GET", "/v1/health", {}, {}, 2000).status != 0) {
            }
        });
        std::this_thread::sleep_for(std::chrono::milliseconds(50 + 37 * round));
        const int rc = dm.terminate();
        drained = true;
        requests.join();
        for (int fd : streams) ::close(fd);
        ASSERT_EQ(rc, 0) << "round " << round << ":\n" << dm.log();
        EXPECT_EQ(dm.log().find("AddressSanitizer"), std::string::npos) << dm.log();
    }
}

// What the routes answered before the drain stops the I/O threads reaches the clients. Cancels
// (DELETE /v1/jobs/{id}, a change committed before its answer) stream in while the daemon
// drains; after a restart, every job whose cancel got no answer must still be queued. A cancel
// committed and then not answered (the answer was on its way when the threads stopped) fails it.
TEST(ServiceRobustness, ChangesCommittedDuringADrainAreAnswered) {
    TempDir d;
    const std::vector<std::string> args = {"--runner",  "fake", "--fake-steps",   "100000",
                                           "--workers", "1",    "--fake-step-ms", "150"};
    constexpr int kJobs = 1500, kClients = 8;
    std::vector<std::string> ids;
    std::vector<int> status(kJobs, -1);
    {
        Daemon dm(d.path(), args);
        ASSERT_TRUE(dm.start()) << dm.log();
        for (int i = 0; i < kJobs; ++i) {
            const Reply r = http(dm.port(), "POST", "/v1/jobs", tiny_spec(i + 1).dump());
            ASSERT_EQ(r.status, 202) << r.body;
            ids.push_back(r.json().value("id", ""));
        }
        std::atomic<int> next{0};
        std::vector<std::thread> clients;
        for (int c = 0; c < kClients; ++c) {
            clients.emplace_back([&] {
                for (int i; (i = next++) < kJobs;) {
                    status[static_cast<std::size_t>(i)] =
                        http(dm.port(), "DELETE", "/v1/jobs/" + ids[static_cast<std::size_t>(i)],
                             {}, {}, 3000)
                            .status;
                }
            });
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(30));
        const int rc = dm.terminate();
        for (auto& c : clients) c.join();
        ASSERT_EQ(rc, 0) << dm.log();
    }
    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    int answered = 0, unanswered = 0;
    for (int i = 0; i < kJobs; ++i) {
        if (status[static_cast<std::size_t>(i)] == 200) ++answered;
        if (status[static_cast<std::size_t>(i)] != 0) continue;
        ++unanswered;
        const auto j =
            http(dm.port(), "GET", "/v1/jobs/" + ids[static_cast<std::size_t>(i)]).json();
        EXPECT_NE(j.value("state", ""), "cancelled")
            << "job " << i << " was cancelled, but its cancel got no answer";
    }
    EXPECT_GT(answered, 0);
    EXPECT_GT(unanswered, 0) << "the drain ended after every cancel: nothing was tested";
    EXPECT_EQ(dm.terminate(), 0) << dm.log();
}
