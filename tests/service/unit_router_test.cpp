// The router as a pure function: real catalog on a temp file, the spec gateway, fake job control.
#include <gtest/gtest.h>

#include "api/router.hpp"
#include "common/sha256.hpp"
#include "test_util.hpp"

using namespace demlab::server;
using demlab::test::TempDir;
using demlab::test::tiny_spec;
using nlohmann::json;

namespace {

class FakeJobs final : public jobs::JobControl {
  public:
    void notify_new_work() override { ++notified; }
    void cancel(const std::string& id) override { cancelled.push_back(id); }
    int busy_workers() const override { return 0; }
    int worker_count() const override { return 1; }
    int notified = 0;
    std::vector<std::string> cancelled;
};

class RouterTest : public ::testing::Test {
  protected:
    RouterTest()
        : cat(dir.path() / "c.sqlite", {}),
          svc(cat, spec, jobs_, reg, nullptr, api::ServiceConfig{dir.path(), {}, false, 5}) {}

    api::Response call(const std::string& method, const std::string& target,
                       const std::string& body = {}, std::map<std::string, std::string> h = {}) {
        api::Request r;
        r.method = method;
        r.target = target;
        r.body = body;
        for (auto& [k, v] : h) r.headers[k] = v;
        return api::route(r, svc);
    }
    static json j(const api::Response& r) { return json::parse(r.body); }

    TempDir dir;
    catalog::Catalog cat;
    std::unique_ptr<demlab::job::SpecGateway> gateway = demlab::job::make_spec_gateway();
    demlab::job::SpecGateway& spec = *gateway;
    FakeJobs jobs_;
    metrics::Registry reg;
    api::Services svc;
};

}  // namespace

TEST_F(RouterTest, SubmitReturns202WithLocationAfterCommit) {
    auto r = call("POST", "/v1/jobs", tiny_spec(1).dump(), {{"Content-Type", "application/json"}});
    ASSERT_EQ(r.status, 202) << r.body;
    std::string id = j(r)["id"];
    EXPECT_EQ(r.header("Location"), "/v1/jobs/" + id);
    EXPECT_TRUE(cat.get_job(id));  // the row exists when the reply exists
    EXPECT_EQ(jobs_.notified, 1);
    auto g = call("GET", "/v1/jobs/" + id);
    EXPECT_EQ(g.status, 200);
    EXPECT_EQ(j(g)["state"], "queued");
}

TEST_F(RouterTest, ErrorsAreProblemJsonWithStableCodes) {
    struct Case {
        std::string method, target, body;
        int status;
        std::string code;
    };
    std::vector<Case> cases = {
        {"POST", "/v1/jobs", "{not json", 400, "demlab.request.001"},
        {"POST", "/v1/jobs", "[1,2]", 422, "demlab.validation.101"},
        {"POST", "/v1/jobs", tiny_spec(1, "III", 1000).dump(), 422, "demlab.validation.104"},
        {"POST", "/v1/jobs", R"({"campaign": {}})", 422, "demlab.validation.102"},
        {"GET", "/v1/jobs/doesnotexist", "", 404, "demlab.resource.001"},
        {"GET", "/v1/nothing", "", 404, "demlab.resource.001"},
        {"PUT", "/v1/jobs", "", 405, "demlab.request.005"},
        {"GET", "/v1/jobs?limit=0", "", 400, "demlab.request.004"},
        {"GET", "/v1/jobs?limit=1001", "", 400, "demlab.request.004"},
        {"GET", "/v1/jobs?state=pending", "", 400, "demlab.request.004"},
        {"GET", "/v1/jobs?created_after=yesterday", "", 400, "demlab.request.004"},
        {"GET", "/v1/jobs?cursor=abc.def", "", 400, "demlab.request.004"},
        {"GET", "/v1/results/x/data/../catalog.sqlite", "", 400, "demlab.request.004"},
        {"POST", "/v1/jobs?priority=99", tiny_spec(1).dump(), 400, "demlab.request.004"},
    };
    for (const auto& c : cases) {
        auto r = call(c.method, c.target, c.body);
        EXPECT_EQ(r.status, c.status) << c.method << " " << c.target << ": " << r.body;
        EXPECT_EQ(r.header("Content-Type"), "application/problem+json") << c.target;
        auto b = json::parse(r.body, nullptr, false);
        ASSERT_TRUE(b.is_object()) << r.body;
        EXPECT_EQ(b["code"], c.code) << c.target;
        EXPECT_EQ(b["status"], c.status);
        EXPECT_EQ(r.body.find(dir.path().string()), std::string::npos) << "server path leaked";
    }
    auto m = call("POST", "/v1/jobs", "{}", {{"Content-Type", "text/plain"}});
    EXPECT_EQ(m.status, 415);
    // A validation problem names its field at the top level as well as in errors[].
    const auto bad_n = j(call("POST", "/v1/jobs", tiny_spec(1, "III", 1000).dump()));
    EXPECT_EQ(bad_n["pointer"], "/loading/n") << bad_n.dump();
    EXPECT_EQ(bad_n["errors"][0]["pointer"], "/loading/n");
}

TEST_F(RouterTest, IdempotencyKeyReplaysOrConflicts) {
    auto body = tiny_spec(1).dump();
    auto a = call("POST", "/v1/jobs", body, {{"Idempotency-Key", "abc"}});
    auto b = call("POST", "/v1/jobs", body, {{"Idempotency-Key", "abc"}});
    ASSERT_EQ(a.status, 202);
    EXPECT_EQ(b.status, 202);
    EXPECT_EQ(a.body, b.body);
    EXPECT_EQ(b.header("Idempotent-Replayed"), "true");
    // Whitespace does not make a body different; a different experiment does.
    auto c = call("POST", "/v1/jobs", " " + body + "\n", {{"Idempotency-Key", "abc"}});
    EXPECT_EQ(c.body, a.body);
    auto d = call("POST", "/v1/jobs", tiny_spec(2).dump(), {{"Idempotency-Key", "abc"}});
    EXPECT_EQ(d.status, 422);
    EXPECT_EQ(j(d)["code"], "demlab.resource.005");
    EXPECT_EQ(cat.list_jobs({}).size(), 1u);
}

TEST_F(RouterTest, SucceededIdenticalSpecReturnsExistingUnlessForced) {
    auto a = call("POST", "/v1/jobs", tiny_spec(1).dump());
    std::string id = j(a)["id"];
    auto cl = cat.claim_next("boot", 1000);
    catalog::ResultRow r;
    r.payload_path = "payloads/" + id + ".h5";
    r.payload_sha256 = "0";
    ASSERT_TRUE(cat.finish_success(id, cl->attempt, r));
    auto b = call("POST", "/v1/jobs", tiny_spec(1).dump());
    EXPECT_EQ(b.status, 200);
    EXPECT_EQ(j(b)["id"], id);
    EXPECT_EQ(j(b)["existing"], true);
    EXPECT_EQ(b.header("Content-Location"), "/v1/jobs/" + id);
    auto c = call("POST", "/v1/jobs?force=true", tiny_spec(1).dump());
    EXPECT_EQ(c.status, 202);
    EXPECT_NE(j(c)["id"], id);
}

TEST_F(RouterTest, EtagGives304UntilTheJobChanges) {
    std::string id = j(call("POST", "/v1/jobs", tiny_spec(1).dump()))["id"];
    auto g = call("GET", "/v1/jobs/" + id);
    std::string etag = g.header("ETag");
    ASSERT_FALSE(etag.empty());
    auto n = call("GET", "/v1/jobs/" + id, "", {{"If-None-Match", etag}});
    EXPECT_EQ(n.status, 304);
    EXPECT_TRUE(n.body.empty());
    call("DELETE", "/v1/jobs/" + id);
    auto m = call("GET", "/v1/jobs/" + id, "", {{"If-None-Match", etag}});
    EXPECT_EQ(m.status, 200);
    EXPECT_EQ(j(m)["state"], "cancelled");
}

TEST_F(RouterTest, PaginationCursorIsBoundToItsQuery) {
    svc.config.max_queued_per_user = 100;
    for (int i = 0; i < 7; ++i) call("POST", "/v1/jobs", tiny_spec(i).dump());
    std::vector<std::string> seen;
    std::string cursor;
    int pages = 0;
    do {
        auto r = call("GET", "/v1/jobs?limit=3&sort=created_at:asc" +
                                 (cursor.empty() ? "" : "&cursor=" + cursor));
        ASSERT_EQ(r.status, 200) << r.body;
        json page = j(r);
        for (auto& it : page["items"]) seen.push_back(it["id"]);
        cursor = page["next_cursor"].is_string() ? page["next_cursor"].get<std::string>() : "";
        if (!cursor.empty()) {
            EXPECT_NE(r.header("Link").find("rel=\"next\""), std::string::npos);
        }
        ++pages;
    } while (!cursor.empty());
    EXPECT_EQ(pages, 3);
    ASSERT_EQ(seen.size(), 7u);
    EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
    auto first = j(call("GET", "/v1/jobs?limit=3&sort=created_at:asc"));
    std::string c = first["next_cursor"];
    auto other = call("GET", "/v1/jobs?limit=3&sort=created_at:asc&series=IV&cursor=" + c);
    EXPECT_EQ(other.status, 400);
    EXPECT_EQ(j(other)["code"], "demlab.request.004");
    std::string bad = c;
    bad[2] = bad[2] == 'x' ? 'y' : 'x';
    EXPECT_EQ(call("GET", "/v1/jobs?limit=3&sort=created_at:asc&cursor=" + bad).status, 400);
    // Default sort is newest first.
    auto desc = j(call("GET", "/v1/jobs?limit=7"));
    EXPECT_EQ(desc["items"][0]["id"], seen.back());
}

TEST_F(RouterTest, QueueCapAnd429) {
    for (int i = 0; i < 5; ++i)
        EXPECT_EQ(call("POST", "/v1/jobs", tiny_spec(i).dump()).status, 202);
    auto r = call("POST", "/v1/jobs", tiny_spec(99).dump());
    EXPECT_EQ(r.status, 429);
    EXPECT_FALSE(r.header("Retry-After").empty());
    EXPECT_EQ(j(r)["code"], "demlab.limits.005");
}

TEST_F(RouterTest, DrainingRefusesSubmissionsButServesReads) {
    svc.draining = true;
    auto r = call("POST", "/v1/jobs", tiny_spec(1).dump());
    EXPECT_EQ(r.status, 503);
    EXPECT_EQ(j(r)["code"], "demlab.system.003");
    EXPECT_EQ(call("GET", "/v1/jobs").status, 200);
    EXPECT_EQ(j(call("GET", "/v1/health"))["status"], "draining");
}

TEST_F(RouterTest, CampaignExpandsIntoJobs) {
    json body = demlab::test::tiny_campaign("sweep", {4, 8}, 1);
    auto r = call("POST", "/v1/jobs", body.dump());
    ASSERT_EQ(r.status, 202) << r.body;
    std::string cid = j(r)["id"];
    EXPECT_EQ(j(r)["job_ids"].size(), 2u);
    EXPECT_EQ(r.header("Location"), "/v1/campaigns/" + cid);
    auto c = j(call("GET", "/v1/campaigns/" + cid));
    EXPECT_EQ(c["job_count"], 2);
    EXPECT_EQ(c["states"]["queued"], 2);
    EXPECT_EQ(j(call("GET", "/v1/jobs?campaign=" + cid))["count"], 2);
    // No analyser in this Services: 501, named; the analyser is
    // handed every finished payload, and a campaign whose jobs are queued has none yet.
    auto none = call("GET", "/v1/campaigns/" + cid + "/analysis");
    EXPECT_EQ(none.status, 501);
    EXPECT_EQ(j(none)["code"], "demlab.system.008");
    std::size_t handed = 99;
    svc.analyse = [&](const std::vector<api::AnalysisInput>& in) {
        handed = in.size();
        return json{{"analysed", json::object()}};
    };
    auto a = call("GET", "/v1/campaigns/" + cid + "/analysis");
    EXPECT_EQ(a.status, 200) << a.body;
    EXPECT_EQ(handed, 0u);
    EXPECT_EQ(j(a)["complete"], false);
    EXPECT_EQ(j(a)["jobs"]["pending"], 2);
    svc.analyse = nullptr;
    // One bad member rejects the whole campaign, naming the member.
    json bad = demlab::test::tiny_campaign("bad", {8, 0}, 1);
    auto b = call("POST", "/v1/jobs", bad.dump());
    EXPECT_EQ(b.status, 422);
    EXPECT_EQ(j(b)["errors"][0]["code"], "demlab.validation.302");
    EXPECT_EQ(j(b)["errors"][0]["pointer"], "/campaign/members/1/loading/n");
}

TEST_F(RouterTest, AuthTokensOwnershipAndRoles) {
    cat.add_user("alice", sha256_hex("tok-a"), "user");
    cat.add_user("bob", sha256_hex("tok-b"), "user");
    cat.add_user("root", sha256_hex("tok-r"), "admin");
    EXPECT_EQ(call("GET", "/v1/jobs").status, 401);
    EXPECT_EQ(call("GET", "/v1/jobs", "", {{"Authorization", "Bearer nope"}}).status, 401);
    EXPECT_EQ(call("GET", "/v1/health").status, 200);  // public
    auto a = call("POST", "/v1/jobs", tiny_spec(1).dump(), {{"Authorization", "Bearer tok-a"}});
    ASSERT_EQ(a.status, 202);
    std::string id = j(a)["id"];
    EXPECT_EQ(j(call("GET", "/v1/jobs/" + id, "", {{"Authorization", "Bearer tok-b"}}))["owner"],
              "alice");  // lab visibility: bob may read
    auto forbid = call("DELETE", "/v1/jobs/" + id, "", {{"Authorization", "Bearer tok-b"}});
    EXPECT_EQ(forbid.status, 403);
    EXPECT_EQ(j(forbid)["code"], "demlab.auth.003");
    EXPECT_EQ(call("DELETE", "/v1/jobs/" + id, "", {{"Authorization", "Bearer tok-r"}}).status,
              200);
    cat.revoke_user("bob");
    EXPECT_EQ(call("GET", "/v1/jobs", "", {{"Authorization", "Bearer tok-b"}}).status, 401);
    // visibility = own: bob cannot see alice's jobs at all.
    cat.add_user("bob", sha256_hex("tok-b2"), "user");
    svc.config.visibility_own = true;
    EXPECT_EQ(call("GET", "/v1/jobs/" + id, "", {{"Authorization", "Bearer tok-b2"}}).status, 404);
    EXPECT_EQ(j(call("GET", "/v1/jobs", "", {{"Authorization", "Bearer tok-b2"}}))["count"], 0);
}

TEST_F(RouterTest, CancelRunningJobAsksTheWorker) {
    std::string id = j(call("POST", "/v1/jobs", tiny_spec(1).dump()))["id"];
    ASSERT_TRUE(cat.claim_next("boot", 1000));
    auto r = call("DELETE", "/v1/jobs/" + id);
    EXPECT_EQ(r.status, 202);
    EXPECT_EQ(j(r)["state"], "cancelling");
    EXPECT_EQ(jobs_.cancelled, std::vector<std::string>{id});
}

TEST_F(RouterTest, EventsRouteSetsUpStreamFromLastEventId) {
    std::string id = j(call("POST", "/v1/jobs", tiny_spec(1).dump()))["id"];
    auto r = call("GET", "/v1/jobs/" + id + "/events", "", {{"Last-Event-ID", "42"}});
    EXPECT_EQ(r.status, 200);
    ASSERT_TRUE(r.sse);
    EXPECT_EQ(r.sse->job_id, id);
    EXPECT_EQ(r.sse->last_event_id, 42);
    EXPECT_EQ(r.header("Content-Type"), "text/event-stream");
    EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/events", "", {{"Last-Event-ID", "-1"}}).status, 400);
}

TEST_F(RouterTest, ResultEndpointsBeforeSuccessAndOpenApi) {
    std::string id = j(call("POST", "/v1/jobs", tiny_spec(1).dump()))["id"];
    auto r = call("GET", "/v1/results/" + id);
    EXPECT_EQ(r.status, 409);
    EXPECT_EQ(j(r)["code"], "demlab.resource.002");
    auto o = call("GET", "/v1/openapi.json");
    EXPECT_EQ(o.status, 200);
    auto doc = json::parse(o.body);
    EXPECT_EQ(doc["openapi"], "3.1.0");
    EXPECT_TRUE(doc["paths"].contains("/v1/jobs"));
    auto m = call("GET", "/v1/metrics");
    EXPECT_NE(m.body.find("demlab_queue_depth 1"), std::string::npos);
    EXPECT_NE(m.body.find("demlab_http_request_duration_seconds_bucket{route=\"/v1/jobs\""),
              std::string::npos);
}

TEST_F(RouterTest, DashboardFilesNeedNoTokenAndRevalidateWithEtag) {
    // With a user, /v1 needs a token; the dashboard's static files do not (they hold no data).
    cat.add_user("alice", sha256_hex("tok-a"), "user");
    EXPECT_EQ(call("GET", "/v1/jobs").status, 401);
    auto index = call("GET", "/");
    ASSERT_EQ(index.status, 200);
    EXPECT_EQ(index.header("Content-Type"), "text/html; charset=utf-8");
    EXPECT_NE(index.body.find("/assets/app.js"), std::string::npos);
    EXPECT_NE(index.header("Content-Security-Policy").find("default-src 'self'"),
              std::string::npos);
    EXPECT_EQ(call("GET", "/index.html").body, index.body);
    auto app = call("GET", "/assets/app.js");
    ASSERT_EQ(app.status, 200);
    EXPECT_EQ(app.header("Content-Type"), "text/javascript; charset=utf-8");
    EXPECT_EQ(app.header("Cache-Control"), "no-cache");
    ASSERT_FALSE(app.header("ETag").empty());
    auto again = call("GET", "/assets/app.js", {}, {{"If-None-Match", app.header("ETag")}});
    EXPECT_EQ(again.status, 304);
    EXPECT_TRUE(again.body.empty());
    EXPECT_EQ(call("GET", "/assets/style.css").header("Content-Type"), "text/css; charset=utf-8");
    EXPECT_EQ(call("GET", "/assets/missing.js").status, 404);
    auto post = call("POST", "/");
    EXPECT_EQ(post.status, 405);
    EXPECT_EQ(post.header("Allow"), "GET, HEAD");
    EXPECT_EQ(call("GET", "/other").status, 404);
}
