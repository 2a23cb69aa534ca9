// Pins and retention: which finished jobs keep their payloads.
#include "catalog/catalog.hpp"
#include "catalog/catalog_rows.hpp"
#include "common/util.hpp"

namespace demlab::server::catalog {

PinOutcome Catalog::set_pin(const std::string& id, const std::string& requester, bool pin) {
    return writer_.run([&](Db& db) {
        auto s = db.prepare("SELECT owner, purged_at, pinned_at FROM jobs WHERE id=?");
        s.bind(1, id);
        if (!s.step()) return PinOutcome::not_found;
        if (s.text(0) != requester) return PinOutcome::forbidden;
        if (pin && !s.is_null(1)) return PinOutcome::purged;
        bool pinned = !s.is_null(2);
        if (pin == pinned) return PinOutcome::unchanged;
        std::int64_t now = now_ms();
        if (pin) {
            db.prepare(
                  "UPDATE jobs SET pinned_by=?, pinned_at=?, updated_at=?, revision=revision+1 "
                  "WHERE id=?")
                .bind(1, requester)
                .bind(2, now)
                .bind(3, now)
                .bind(4, id)
                .run();
        } else {
            db.prepare(
                  "UPDATE jobs SET pinned_by=NULL, pinned_at=NULL, updated_at=?, "
                  "revision=revision+1 WHERE id=?")
                .bind(1, now)
                .bind(2, id)
                .run();
        }
        add_event(db, id, pin ? "pinned" : "unpinned", {{"job_id", id}, {"by", requester}});
        return PinOutcome::changed;
    });
}

std::vector<PurgedJob> Catalog::mark_expired(const RetentionPolicy& p, std::int64_t now,
                                             int limit) {
    if (!p.active()) return {};
    return writer_.run([&](Db& db) {
        std::vector<PurgedJob> out;
        auto pick = [&](const char* states, std::int64_t age_ms) {
            auto s = db.prepare(std::string("SELECT j.id, j.state, r.payload_path FROM jobs j "
                                            "LEFT JOIN results r ON r.job_id=j.id WHERE "
                                            "j.state IN ") +
                                states +
                                " AND j.pinned_at IS NULL AND j.purged_at IS NULL AND "
                                "j.finished_at IS NOT NULL AND j.finished_at <= ? ORDER BY "
                                "j.finished_at LIMIT ?");
            s.bind(1, now - age_ms).bind(2, limit - static_cast<int>(out.size()));
            while (s.step()) out.push_back({s.text(0), s.text(1), s.opt_text(2)});
        };
        if (p.failed_ms) pick("('failed','cancelled')", *p.failed_ms);
        if (p.succeeded_ms && static_cast<int>(out.size()) < limit) {
            pick("('succeeded')", *p.succeeded_ms);
        }
        // Marked in the same transaction that chose them: a pin that commits later sees
        // purged_at and is refused, one that committed earlier kept the job out of the list.
        auto mark =
            db.prepare("UPDATE jobs SET purged_at=?, updated_at=?, revision=revision+1 WHERE id=?");
        for (const auto& j : out) {
            mark.reset();
            mark.bind(1, now).bind(2, now_ms()).bind(3, j.id).run();
            add_event(db, j.id, "purged", {{"job_id", j.id}, {"state", j.state}});
        }
        return out;
    });
}

}  // namespace demlab::server::catalog
