// What jobs leave behind: their events, result summaries and campaigns.
#include "catalog/catalog.hpp"
#include "catalog/catalog_rows.hpp"

namespace demlab::server::catalog {

std::vector<EventRow> Catalog::events_after(const std::string& job_id, std::int64_t after_id,
                                            int limit) {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT id, job_id, type, data, created_at FROM events WHERE job_id=? AND id>? ORDER BY "
        "id LIMIT ?");
    s.bind(1, job_id).bind(2, after_id).bind(3, limit);
    std::vector<EventRow> out;
    while (s.step()) out.push_back({s.i64(0), s.text(1), s.text(2), s.text(3), s.i64(4)});
    return out;
}

std::optional<ResultRow> Catalog::get_result(const std::string& job_id) {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT job_id, summary, payload_path, payload_size, payload_sha256, steps, wall_time_s, "
        "code_version, created_at FROM results WHERE job_id=?");
    s.bind(1, job_id);
    if (!s.step()) return std::nullopt;
    ResultRow r;
    r.job_id = s.text(0);
    r.summary = nlohmann::json::parse(s.text(1), nullptr, false);
    r.payload_path = s.text(2);
    r.payload_size = s.i64(3);
    r.payload_sha256 = s.text(4);
    r.steps = s.i64(5);
    r.wall_time_s = s.f64(6);
    r.code_version = s.text(7);
    r.created_at = s.i64(8);
    return r;
}

std::optional<CampaignRow> Catalog::get_campaign(const std::string& id) {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT id, owner, name, body, job_count, created_at FROM campaigns WHERE id=?");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    CampaignRow c;
    c.id = s.text(0);
    c.owner = s.text(1);
    c.name = s.opt_text(2);
    c.body = nlohmann::json::parse(s.text(3), nullptr, false);
    c.job_count = s.i64(4);
    c.created_at = s.i64(5);
    return c;
}

std::vector<std::pair<std::string, std::int64_t>> Catalog::campaign_state_counts(
    const std::string& id) {
    auto db = readers_.acquire();
    auto s = db->prepare("SELECT state, count(*) FROM jobs WHERE campaign_id=? GROUP BY state");
    s.bind(1, id);
    std::vector<std::pair<std::string, std::int64_t>> out;
    while (s.step()) out.emplace_back(s.text(0), s.i64(1));
    return out;
}

}  // namespace demlab::server::catalog
