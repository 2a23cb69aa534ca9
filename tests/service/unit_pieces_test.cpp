// Small pure pieces: SHA-256, cursors, SSE framing, metrics text, problems, targets, times.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "api/cursor.hpp"
#include "api/http_types.hpp"
#include "api/payload_cache.hpp"
#include "api/problem.hpp"
#include "api/sse.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"
#include "metrics/metrics.hpp"
#include "test_util.hpp"

using namespace demlab::server;

TEST(Sha256, KnownVectors) {
    EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(sha256_hex("abc"),
              "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    std::string million(1000000, 'a');
    EXPECT_EQ(sha256_hex(million),
              "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
    Sha256Stream s;  // streaming in odd pieces equals one shot
    for (std::size_t i = 0; i < million.size(); i += 977) {
        s.update(million.data() + i, std::min<std::size_t>(977, million.size() - i));
    }
    EXPECT_EQ(s.final_hex(), sha256_hex(million));
}

TEST(Cursor, RoundTripAndTamperDetection) {
    api::CursorPosition p{1765500000123, "j0123abc", true, "ffee"};
    std::string c = api::encode_cursor(p, "secret-1");
    auto back = api::decode_cursor(c, "secret-1");
    ASSERT_TRUE(back);
    EXPECT_EQ(back->created_at, p.created_at);
    EXPECT_EQ(back->id, p.id);
    EXPECT_EQ(back->ascending, true);
    EXPECT_EQ(back->filter_hash, "ffee");
    EXPECT_FALSE(api::decode_cursor(c, "secret-2"));  // other daemon's secret
    for (std::size_t i = 0; i < c.size(); i += 3) {   // any flipped character is caught
        std::string t = c;
        t[i] = t[i] == 'A' ? 'B' : 'A';
        if (t == c) continue;
        EXPECT_FALSE(api::decode_cursor(t, "secret-1")) << "position " << i;
    }
    // A forged payload with a recomputed-looking but wrong MAC is refused.
    std::string forged =
        base64url_encode(R"({"a":true,"c":1,"f":"ffee","i":"x"})") + "." + std::string(32, '0');
    EXPECT_FALSE(api::decode_cursor(forged, "secret-1"));
    EXPECT_FALSE(api::decode_cursor("garbage", "secret-1"));
}

TEST(Sse, FramingSplitsMultilineData) {
    EXPECT_EQ(api::sse_frame(7, "state", R"({"state":"running"})"),
              "id: 7\nevent: state\ndata: {\"state\":\"running\"}\n\n");
    EXPECT_EQ(api::sse_frame(8, "log", "a\nb"), "id: 8\nevent: log\ndata: a\ndata: b\n\n");
    EXPECT_EQ(api::sse_keepalive().front(), ':');
    EXPECT_EQ(api::sse_retry(2000), "retry: 2000\n\n");
}

TEST(Metrics, CommitsAndTheirWaitsAreTwoHistograms) {
    metrics::Registry r;
    r.observe_commit(0.0001, 0.00025, {0.0004, 0.0009});
    r.observe_commit(0.002, 0.004, {0.006});
    const std::string text = r.render({});
    EXPECT_NE(text.find("# TYPE demlab_catalog_commit_seconds histogram"), std::string::npos);
    EXPECT_NE(text.find("demlab_catalog_commit_seconds_bucket{le=\"0.0003\"} 1\n"),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("demlab_catalog_commit_seconds_count 2\n"), std::string::npos);
    EXPECT_NE(text.find("demlab_catalog_commit_wait_seconds_bucket{le=\"0.0005\"} 1\n"),
              std::string::npos);
    EXPECT_NE(text.find("demlab_catalog_commit_wait_seconds_bucket{le=\"0.001\"} 2\n"),
              std::string::npos);
    EXPECT_NE(text.find("demlab_catalog_commit_wait_seconds_count 3\n"), std::string::npos);
    EXPECT_NE(text.find("demlab_catalog_transaction_work_seconds_bucket{le=\"0.0001\"} 1\n"),
              std::string::npos);
}

TEST(Metrics, HistogramIsCumulativeAndCountsMatch) {
    metrics::Registry r;
    r.observe_request("/v1/jobs", "POST", 202, 0.0007);
    r.observe_request("/v1/jobs", "POST", 202, 0.003);
    r.observe_request("/v1/jobs", "POST", 422, 7.0);
    r.observe_job("succeeded", 2.0);
    r.set_particle_steps_per_s(1234.5);
    metrics::Registry::Snapshot s;
    s.jobs_by_state = {{"queued", 4}, {"running", 1}};
    s.workers = 2;
    s.running_workers = 1;
    std::string text = r.render(s);
    EXPECT_NE(text.find("demlab_queue_depth 4\n"), std::string::npos);
    EXPECT_NE(text.find("demlab_jobs{state=\"running\"} 1\n"), std::string::npos);
    EXPECT_NE(text.find("demlab_jobs{state=\"failed\"} 0\n"), std::string::npos);
    EXPECT_NE(text.find("# TYPE demlab_http_request_duration_seconds histogram"),
              std::string::npos);
    EXPECT_NE(
        text.find(
            "demlab_http_request_duration_seconds_bucket{route=\"/v1/jobs\",le=\"0.001\"} 1\n"),
        std::string::npos);
    EXPECT_NE(
        text.find(
            "demlab_http_request_duration_seconds_bucket{route=\"/v1/jobs\",le=\"0.005\"} 2\n"),
        std::string::npos);
    EXPECT_NE(
        text.find(
            "demlab_http_request_duration_seconds_bucket{route=\"/v1/jobs\",le=\"+Inf\"} 3\n"),
        std::string::npos);
    EXPECT_NE(text.find("demlab_http_request_duration_seconds_count{route=\"/v1/jobs\"} 3\n"),
              std::string::npos);
    EXPECT_NE(
        text.find("demlab_http_requests_total{route=\"/v1/jobs\",method=\"POST\",code=\"422\"} 1"),
        std::string::npos);
    EXPECT_NE(text.find("demlab_particle_steps_per_second 1234.5\n"), std::string::npos);
    EXPECT_NE(text.find("demlab_job_duration_seconds_count{state=\"succeeded\"} 1\n"),
              std::string::npos);
    // Every non-comment line is "name{labels} value" or "name value".
    std::size_t start = 0;
    while (start < text.size()) {
        auto nl = text.find('\n', start);
        std::string line = text.substr(start, nl - start);
        start = nl + 1;
        if (line.empty() || line[0] == '#') continue;
        auto sp = line.rfind(' ');
        ASSERT_NE(sp, std::string::npos) << line;
        EXPECT_NO_THROW((void)std::stod(line.substr(sp + 1))) << line;
    }
    EXPECT_EQ(metrics::label_escape("a\"b\\c\nd"), "a\\\"b\\\\c\\nd");
}

TEST(Problem, CarriesStableCodeAndMediaType) {
    auto r = api::problem(404, "demlab.resource.001", "Job not found", "no job 'x'");
    EXPECT_EQ(r.status, 404);
    EXPECT_EQ(r.header("Content-Type"), "application/problem+json");
    auto j = nlohmann::json::parse(r.body);
    EXPECT_EQ(j["code"], "demlab.resource.001");
    EXPECT_EQ(j["status"], 404);
    EXPECT_EQ(j["type"], "urn:demlab:problem:demlab.resource.001");
    auto v = api::validation_problem(nlohmann::json::array({{{"code", "demlab.validation.104"},
                                                             {"status", 422},
                                                             {"pointer", "/n"},
                                                             {"detail", "n out of range"}}}));
    EXPECT_EQ(v.status, 422);
    auto vj = nlohmann::json::parse(v.body);
    EXPECT_EQ(vj["code"], "demlab.validation.104");
    EXPECT_EQ(vj["errors"][0]["pointer"], "/n");
    // A bogus status in a problem never escapes the 4xx range.
    auto w = api::validation_problem(nlohmann::json::array({{{"status", 200}}}));
    EXPECT_EQ(w.status, 422);
}

TEST(Target, DecodesQueryAndRejectsBadEscapes) {
    auto t = api::parse_target("/v1/jobs?state=queued&state=running&series=III%20b&x=a+b");
    ASSERT_TRUE(t);
    EXPECT_EQ(t->path, "/v1/jobs");
    EXPECT_EQ(t->all("state"), (std::vector<std::string>{"queued", "running"}));
    EXPECT_EQ(*t->get("series"), "III b");
    EXPECT_EQ(*t->get("x"), "a b");
    EXPECT_FALSE(t->get("nope"));
    EXPECT_FALSE(api::parse_target("/v1/jobs?x=%zz"));
    EXPECT_FALSE(api::parse_target("/v1/jobs%2"));
    EXPECT_EQ(api::parse_target("/v1/results/a/data/%2e%2e/x")->path, "/v1/results/a/data/../x");
}

TEST(Time, Rfc3339RoundTrip) {
    std::int64_t ms = 1765517410123;
    std::string s = rfc3339(ms);
    EXPECT_EQ(s, "2025-12-12T05:30:10.123Z");
    EXPECT_EQ(parse_rfc3339(s), ms);
    EXPECT_EQ(parse_rfc3339("2025-12-12T06:30:10.123+01:00"), ms);
    EXPECT_EQ(parse_rfc3339("2025-12-12"), 1765497600000);
    EXPECT_FALSE(parse_rfc3339("2025-13-12"));
    EXPECT_FALSE(parse_rfc3339("yesterday"));
    EXPECT_FALSE(parse_rfc3339("2025-12-12T05:30:10"));  // no zone
}

TEST(Ids, TimeSortableAndUnique) {
    std::string a = new_id("j");
    std::string b = new_id("j");
    EXPECT_NE(a, b);
    EXPECT_EQ(a.size(), 21u);
    EXPECT_LE(a.substr(0, 13), b.substr(0, 13));
    EXPECT_EQ(random_hex(32).size(), 64u);
}

namespace {
// A payload reader that counts its reads: one 6 x 4 dataset and one 1-D dataset of 5.
struct CountingPayloads final : demlab::server::api::PayloadAccess {
    int lists = 0, reads = 0;
    std::vector<demlab::server::api::DatasetInfo> list(const std::filesystem::path&) override {
        ++lists;
        return {{"/p/m", {6, 4}, "float64", "1", "matrix"}, {"/p/v", {5}, "float64", "1", "v"}};
    }
    demlab::server::api::Block read(const std::filesystem::path&, const std::string& dataset,
                                    std::uint64_t r0, std::uint64_t r1, std::uint64_t c0,
                                    std::uint64_t c1) override {
        ++reads;
        const std::uint64_t cols = dataset == "/p/m" ? 4 : 1;
        demlab::server::api::Block b;
        b.dims = cols > 1 ? std::vector<std::uint64_t>{r1 - r0, c1 - c0}
                          : std::vector<std::uint64_t>{r1 - r0};
        for (auto i = r0; i < r1; ++i)
            for (auto j = c0; j < c1; ++j) b.values.push_back(static_cast<double>(10 * i + j));
        return b;
    }
};
}  // namespace

// Slices of a kept dataset are cut from memory, equal to what the file gives; the budget evicts
// the least recently used; a replaced file (other size or mtime) is read again.
TEST(DatasetCache, SlicesComeFromMemoryAndEqualTheFile) {
    demlab::test::TempDir d;
    const auto file = d.path() / "x.h5";
    { std::ofstream(file) << "payload"; }
    auto inner = std::make_unique<CountingPayloads>();
    CountingPayloads* raw = inner.get();
    CountingPayloads reference;
    demlab::server::api::CachedPayloadAccess cache(std::move(inner), 1 << 20);
    const auto a = cache.read(file, "/p/m", 1, 3, 2, 4);
    const auto b = cache.read(file, "/p/m", 0, 6, 0, 1);
    const auto v = cache.read(file, "/p/v", 2, 5, 0, 1);
    EXPECT_EQ(a.values, reference.read(file, "/p/m", 1, 3, 2, 4).values);
    EXPECT_EQ(a.dims, (std::vector<std::uint64_t>{2, 2}));
    EXPECT_EQ(b.values, reference.read(file, "/p/m", 0, 6, 0, 1).values);
    EXPECT_EQ(v.values, reference.read(file, "/p/v", 2, 5, 0, 1).values);
    EXPECT_EQ(v.dims, (std::vector<std::uint64_t>{3}));
    EXPECT_EQ(raw->reads, 2);  // one whole read per dataset
    EXPECT_EQ(cache.hits(), 1u);
    cache.list(file);
    cache.list(file);
    EXPECT_EQ(raw->lists, 1);
    // The same name with other content is another payload.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    { std::ofstream(file) << "another payload"; }
    cache.read(file, "/p/m", 0, 1, 0, 1);
    EXPECT_EQ(raw->reads, 3);
    // A budget of one matrix (6 x 4 doubles, 192 bytes; a quarter of it bounds an entry):
    // reading the vector evicts nothing it does not have to, and a too-large dataset bypasses.
    auto small_inner = std::make_unique<CountingPayloads>();
    CountingPayloads* small_raw = small_inner.get();
    demlab::server::api::CachedPayloadAccess small(std::move(small_inner), 100);
    small.read(file, "/p/m", 0, 1, 0, 1);
    small.read(file, "/p/m", 0, 1, 0, 1);
    EXPECT_EQ(small_raw->reads, 2) << "a dataset over a quarter of the budget must not be kept";
    small.read(file, "/p/v", 0, 1, 0, 1);  // 40 bytes: over 25 as well
    EXPECT_EQ(small_raw->reads, 3);
}

// Rendered answers: kept by key, least recently used out within a quarter of the budget, and
// none larger than a quarter of that; the default PayloadAccess keeps nothing.
TEST(DatasetCache, RenderedAnswersAreKeptByKeyWithinTheirShareOfTheBudget) {
    using demlab::server::api::RenderedAnswer;
    demlab::server::api::CachedPayloadAccess cache(std::make_unique<CountingPayloads>(), 4000);
    auto answer = [](char c) {
        return std::make_shared<const RenderedAnswer>(
            RenderedAnswer{"application/json", std::string(200, c)});
    };
    EXPECT_EQ(cache.rendered("h|a"), nullptr);
    cache.keep_rendered("h|a", answer('a'));
    cache.keep_rendered("h|b", answer('b'));
    ASSERT_NE(cache.rendered("h|a"), nullptr);  // a is now the most recent
    EXPECT_EQ(cache.rendered("h|a")->body, std::string(200, 'a'));
    EXPECT_EQ(cache.rendered("h|b")->content_type, "application/json");
    cache.rendered("h|a");
    for (char c : {'c', 'd', 'e'}) cache.keep_rendered(std::string("h|") + c, answer(c));
    // 1,000 bytes for answers of ~203 bytes: four fit, b (least recent) went first.
    EXPECT_EQ(cache.rendered("h|b"), nullptr);
    EXPECT_NE(cache.rendered("h|a"), nullptr);
    EXPECT_NE(cache.rendered("h|e"), nullptr);
    cache.keep_rendered("h|big", std::make_shared<const RenderedAnswer>(
                                     RenderedAnswer{"text/csv", std::string(300, 'x')}));
    EXPECT_EQ(cache.rendered("h|big"), nullptr) << "over a quarter of the answers' share";
    CountingPayloads plain;
    plain.keep_rendered("h|a", answer('a'));
    EXPECT_EQ(plain.rendered("h|a"), nullptr);
}
