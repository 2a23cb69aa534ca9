// Hostile and heavy clients against the real daemon: bad input of every kind, slow clients,
// tokens and ownership, path traversal, 50 concurrent clients. The daemon must stay up.
#include <gtest/gtest.h>

#include <atomic>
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
    for (int k = 0; k < 3; ++k)
        EXPECT_EQ(http(port, "POST", "/v1/jobs", tiny_spec(k + 1).dump()).status, 202);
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
    // Dataset paths are validated: traversal is refused, whatever the encoding.
    for (const char* p :
         {"../catalog.sqlite", "%2e%2e/%2e%2e/etc/passwd", "a/../../x", "/etc/passwd"}) {
        auto r = http(port, "GET", "/v1/results/" + id + "/data/" + std::string(p), "", as(root));
        EXPECT_TRUE(r.status == 400 || r.status == 404) << p << " -> " << r.status;
        EXPECT_EQ(r.header("content-type"), "application/problem+json") << p;
    }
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
