// demlabd terminating TLS itself (--tls-cert/--tls-key): the CLI and the Python client against
// it directly, a lab CA made with `openssl` as docs/operations.md says, and the defences that a
// TLS listener adds or must keep (handshake timeout, plain HTTP to the TLS port, per-address
// cap, a bad certificate or key refused at startup).
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "harness.hpp"
#include "test_util.hpp"

using namespace demlab::test;

namespace {

struct Pki {
    std::string ca, cert, key;  ///< the lab CA's certificate; the server's certificate and key
};

std::string sh(const std::string& s) { return "'" + s + "'"; }

/// A lab CA and a certificate for localhost signed by it, in `dir`; empty when there is no
/// `openssl` command (the test is then skipped).
Pki make_pki(const std::filesystem::path& dir, std::string* out) {
    const std::string d = dir.string();
    {
        std::ofstream ext(dir / "server.ext");
        ext << "subjectAltName=DNS:localhost\nextendedKeyUsage=serverAuth\n";
    }
    auto [rc, text] = run_command(
        "cd " + sh(d) +
        " && (openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj '/CN=demlab test CA'"
        " -keyout ca.key -out ca.pem"
        " && openssl req -newkey rsa:2048 -nodes -subj /CN=localhost -keyout server.key"
        " -out server.csr"
        " && openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2"
        " -extfile server.ext -out server.pem) 2>&1");
    *out = text;
    if (rc != 0) return {};
    return {d + "/ca.pem", d + "/server.pem", d + "/server.key"};
}

/// A fake runner of 3 steps of `step_ms`, TLS with `p`'s certificate, short timeouts.
std::vector<std::string> tls_args(const Pki& p, const std::string& step_ms = "5",
                                  std::vector<std::string> more = {}) {
    std::vector<std::string> a = {"--runner",          "fake",  "--fake-steps",      "3",
                                  "--fake-step-ms",    step_ms, "--workers",         "2",
                                  "--tls-cert",        p.cert,  "--tls-key",         p.key,
                                  "--read-timeout-ms", "600",   "--idle-timeout-ms", "2000"};
    a.insert(a.end(), more.begin(), more.end());
    return a;
}

std::string cli(std::uint16_t port) {
    return std::string(DEMLAB_CLI_PATH) + " --server https://localhost:" + std::to_string(port);
}

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// No relay: the CLI verifies demlabd's own certificate against the lab CA (--cacert or
// DEMLAB_CACERT) and lists, submits and follows the job's event stream (with keep-alive
// comments) over TLS; without the CA it refuses (exit 3) before sending anything. SIGTERM
// still drains and exits 0.
TEST(ServiceTls, CliListsSubmitsAndFollowsOverHttps) {
    TempDir d;
    std::string made;
    const Pki pki = make_pki(d.path(), &made);
    if (pki.ca.empty()) GTEST_SKIP() << "no openssl command: " << made;
    Daemon dm(d.path() / "data", tls_args(pki, "150", {"--sse-keepalive-ms", "100"}));
    ASSERT_TRUE(dm.start()) << dm.log();
    EXPECT_NE(dm.log().find("listening on https://127.0.0.1:" + std::to_string(dm.port())),
              std::string::npos)
        << dm.log();
    auto [rc, out] = run_command(cli(dm.port()) + " --cacert " + pki.ca + " list 2>&1");
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("LABEL"), std::string::npos) << out;
    auto [untrusted_rc, untrusted] = run_command(cli(dm.port()) + " list 2>&1");
    EXPECT_EQ(untrusted_rc, 3) << untrusted;
    EXPECT_NE(untrusted.find("certificate verify failed"), std::string::npos) << untrusted;
    {
        std::ofstream f(d.path() / "spec.json");
        f << tiny_spec(4).dump();
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto [wait_rc, waited] =
        run_command("DEMLAB_CACERT=" + pki.ca + " " + cli(dm.port()) + " submit " +
                    (d.path() / "spec.json").string() + " --wait 2>&1");
    EXPECT_EQ(wait_rc, 0) << waited;
    EXPECT_NE(waited.find("succeeded"), std::string::npos) << waited;
    EXPECT_GT(ms_since(t0), 300) << "3 steps of 150 ms: the stream was followed, " << waited;
    EXPECT_EQ(dm.terminate(), 0) << dm.log();
}

// Plain HTTP to the TLS port: no HTTP reply (there is no TLS session to send one in), the
// connection is closed at once, and the daemon goes on serving https.
TEST(ServiceTls, PlainHttpToTheTlsPortIsClosedWithoutAReply) {
    TempDir d;
    std::string made;
    const Pki pki = make_pki(d.path(), &made);
    if (pki.ca.empty()) GTEST_SKIP() << "no openssl command: " << made;
    Daemon dm(d.path() / "data", tls_args(pki));
    ASSERT_TRUE(dm.start()) << dm.log();
    for (int i = 0; i < 3; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        const std::string raw =
            raw_exchange(dm.port(), "GET /v1/health HTTP/1.1\r\nHost: localhost\r\n\r\n", 5000);
        EXPECT_EQ(raw.find("HTTP/"), std::string::npos) << raw;
        EXPECT_LT(ms_since(t0), 2000) << "closed at once, not at a timeout";
    }
    EXPECT_EQ(http(dm.port(), "GET", "/v1/health").status, 0);
    auto [rc, out] = run_command(cli(dm.port()) + " --cacert " + pki.ca + " list 2>&1");
    EXPECT_EQ(rc, 0) << out;
    EXPECT_EQ(dm.terminate(), 0) << dm.log();
}

// A client that connects and sends nothing, or half a ClientHello, holds its slot only for the
// handshake timeout (the read timeout, here 600 ms): with two such clients at the per-address
// cap of 2, a third connection is refused, and once they are dropped the CLI gets through. The
// TLS files come from the config file this time.
TEST(ServiceTls, SilentClientsAreDroppedAfterTheHandshakeTimeout) {
    TempDir d;
    std::string made;
    const Pki pki = make_pki(d.path(), &made);
    if (pki.ca.empty()) GTEST_SKIP() << "no openssl command: " << made;
    {
        std::ofstream f(d.path() / "demlabd.toml");
        f << "tls-cert = \"" << pki.cert << "\"\ntls-key = \"" << pki.key << "\"\n"
          << "read-timeout-ms = 600\nmax-connections-per-address = 2\n";
    }
    Daemon dm(d.path() / "data",
              {"--runner", "fake", "--config", (d.path() / "demlabd.toml").string()});
    ASSERT_TRUE(dm.start()) << dm.log();
    std::string silent_out, partial_out;
    double silent_ms = 0, partial_ms = 0;
    std::thread silent([&] {
        const auto t0 = std::chrono::steady_clock::now();
        silent_out = raw_exchange(dm.port(), "", 10000);
        silent_ms = ms_since(t0);
    });
    std::thread partial([&] {
        const auto t0 = std::chrono::steady_clock::now();
        // A TLS handshake record's header announcing 512 bytes, then nothing.
        partial_out = raw_exchange(dm.port(), std::string("\x16\x03\x01\x02\x00", 5), 10000);
        partial_ms = ms_since(t0);
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    auto [busy_rc, busy] = run_command(cli(dm.port()) + " --cacert " + pki.ca + " list 2>&1");
    EXPECT_NE(busy_rc, 0) << "the two silent clients fill this address's slots: " << busy;
    silent.join();
    partial.join();
    EXPECT_TRUE(silent_out.empty()) << silent_out;
    EXPECT_GT(silent_ms, 400);
    EXPECT_LT(silent_ms, 5000) << "dropped by the handshake timeout, not kept";
    EXPECT_GT(partial_ms, 400);
    EXPECT_LT(partial_ms, 5000) << "a half ClientHello is dropped too";
    auto [rc, out] = run_command(cli(dm.port()) + " --cacert " + pki.ca + " list 2>&1");
    EXPECT_EQ(rc, 0) << "the slots are free again: " << out;
    EXPECT_EQ(dm.terminate(), 0) << dm.log();
}

// One of the two options alone, on the command line or in the config file, and files that
// cannot serve: refused at startup with exit 2 (a bad setting) and a message naming the option.
TEST(ServiceTls, CertOrKeyAloneOrUnusableIsRefusedAtStartup) {
    TempDir d;
    std::string made;
    const Pki pki = make_pki(d.path(), &made);
    if (pki.ca.empty()) GTEST_SKIP() << "no openssl command: " << made;
    const std::string demlabd =
        std::string(DEMLABD_PATH) + " --data " + (d.path() / "data").string() + " --port 0";
    auto expect_refused = [&](const std::string& args, const std::string& names) {
        auto [rc, out] = run_command(demlabd + " " + args + " 2>&1");
        EXPECT_EQ(rc, 2) << args << ": " << out;
        EXPECT_NE(out.find(names), std::string::npos) << args << ": " << out;
        EXPECT_EQ(out.find("listening"), std::string::npos) << args << ": " << out;
    };
    expect_refused("--tls-cert " + pki.cert, "--tls-key");
    expect_refused("--tls-key " + pki.key, "--tls-cert");
    {
        std::ofstream f(d.path() / "cert-only.toml");
        f << "tls-cert = \"" << pki.cert << "\"\n";
    }
    expect_refused("--config " + (d.path() / "cert-only.toml").string(), "--tls-key");
    // The CA's key is not the server certificate's.
    expect_refused("--tls-cert " + pki.cert + " --tls-key " + d.path().string() + "/ca.key",
                   "--tls-key " + d.path().string() + "/ca.key: not the private key");
    expect_refused("--tls-cert " + pki.key + " --tls-key " + pki.key, "--tls-cert " + pki.key);
    expect_refused("--tls-cert " + pki.cert + " --tls-key " + pki.cert, "--tls-key " + pki.cert);
    expect_refused("--tls-cert " + d.path().string() + "/missing.pem --tls-key " + pki.key,
                   "--tls-cert");
}

// The Python client over https with cafile=: submit, follow the event stream, list and fetch a
// payload (a streamed file body) on one keep-alive TLS connection; without the CA it refuses.
TEST(ServiceTls, PythonClientSpeaksHttpsWithCafile) {
    if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
    TempDir d;
    std::string made;
    const Pki pki = make_pki(d.path(), &made);
    if (pki.ca.empty()) GTEST_SKIP() << "no openssl command: " << made;
    Daemon dm(d.path() / "data", tls_args(pki));
    ASSERT_TRUE(dm.start()) << dm.log();
    const std::string src = DEMLAB_SOURCE_DIR;
    auto [rc, out] =
        run_command("DEMLAB_SERVER=https://localhost:" + std::to_string(dm.port()) +
                    " /usr/bin/python3 " + src + "/tests/service/python_client_tls_check.py " +
                    src + "/client/python " + pki.ca + " " + d.path().string() + " 2>&1");
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("python client tls ok"), std::string::npos) << out;
    EXPECT_EQ(dm.terminate(), 0) << dm.log();
}
