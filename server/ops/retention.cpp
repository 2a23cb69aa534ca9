#include "ops/retention.hpp"

#include <cmath>
#include <stdexcept>

#include "common/log.hpp"
#include "common/util.hpp"
#include "spec/codes.hpp"

namespace demlab::server::ops {

namespace {

/// A relative path inside the data directory (no absolute paths, no "..").
bool safe_relative(const std::filesystem::path& p) {
    if (p.empty() || p.is_absolute()) return false;
    for (const auto& part : p) {
        if (part == "..") return false;
    }
    return true;
}

}  // namespace

std::optional<std::int64_t> parse_retention_days(const std::string& flag, const std::string& v) {
    if (v == "keep") return std::nullopt;
    std::size_t pos = 0;
    double days = -1;
    try {
        days = std::stod(v, &pos);
    } catch (...) {
        pos = 0;
    }
    if (pos != v.size() || v.empty() || !std::isfinite(days) || days < 0 || days > 36500) {
        throw std::invalid_argument(flag + ": '" + v +
                                    "' is not allowed; use 'keep' (the default: never delete) "
                                    "or a number of days in [0, 36500], e.g. 30 or 0.5");
    }
    return static_cast<std::int64_t>(std::llround(days * 86400.0 * 1000.0));
}

SweepReport sweep(catalog::Catalog& cat, const std::filesystem::path& data_dir,
                  const catalog::RetentionPolicy& policy, std::int64_t now_ms) {
    SweepReport rep;
    if (!policy.active()) return rep;
    constexpr int batch = 500;
    for (;;) {
        auto jobs = cat.mark_expired(policy, now_ms, batch);
        for (const auto& j : jobs) {
            std::vector<std::filesystem::path> files = {
                std::filesystem::path("payloads") / (j.id + ".h5"),
                std::filesystem::path("payloads") / (j.id + ".h5.partial"),
                std::filesystem::path("payloads") / (j.id + ".h5.partial.journal"),
                std::filesystem::path("payloads") / (j.id + ".h5.partial.flushing"),
                std::filesystem::path("payloads") / (j.id + ".h5.ckpt"),
                std::filesystem::path("checkpoints") / (j.id + ".ckpt")};
            if (j.payload_path && safe_relative(*j.payload_path)) {
                files.emplace_back(*j.payload_path);
            }
            int n = 0;
            std::uint64_t bytes = 0;
            for (const auto& rel : files) {
                std::error_code ec;
                auto p = data_dir / rel;
                auto size = std::filesystem::file_size(p, ec);
                if (ec) continue;
                if (std::filesystem::remove(p, ec)) {
                    ++n;
                    bytes += size;
                } else if (ec) {
                    log::error("retention.delete_failed",
                               "cannot delete " + rel.string() + ": " + ec.message(), j.id,
                               spec::codes::io_error);
                }
            }
            rep.files += n;
            rep.bytes += bytes;
            log::info("retention.purged", "deleted the files of a " + j.state + " job", j.id, {},
                      {{"files", n}, {"bytes", bytes}, {"state", j.state}});
        }
        rep.jobs += static_cast<int>(jobs.size());
        if (static_cast<int>(jobs.size()) < batch) break;
    }
    return rep;
}

RetentionTask::RetentionTask(catalog::Catalog& cat, std::filesystem::path data_dir,
                             catalog::RetentionPolicy policy, std::int64_t interval_ms,
                             metrics::Registry& metrics, std::function<std::int64_t()> clock)
    : cat_(cat),
      data_(std::move(data_dir)),
      policy_(policy),
      interval_ms_(std::max<std::int64_t>(interval_ms, 10)),
      metrics_(metrics),
      clock_(clock ? std::move(clock) : std::function<std::int64_t()>(now_ms)) {}

RetentionTask::~RetentionTask() { stop(); }

void RetentionTask::start() {
    if (!policy_.active() || thread_.joinable()) return;
    thread_ = std::thread([this] { loop(); });
}

void RetentionTask::stop() {
    {
        std::lock_guard lk(mu_);
        stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
}

void RetentionTask::loop() {
    for (;;) {
        try {
            auto rep = sweep(cat_, data_, policy_, clock_());
            metrics_.count_purged(static_cast<std::uint64_t>(rep.jobs), rep.bytes, now_ms());
            log::write(rep.jobs > 0 ? log::Level::info : log::Level::debug, "retention.sweep",
                       "retention sweep done", {}, {},
                       {{"jobs", rep.jobs}, {"files", rep.files}, {"bytes", rep.bytes}});
        } catch (const std::exception& e) {
            log::error("retention.failed", e.what(), {}, spec::codes::internal_error);
        }
        std::unique_lock lk(mu_);
        if (cv_.wait_for(lk, std::chrono::milliseconds(interval_ms_), [&] { return stop_; })) {
            return;
        }
    }
}

}  // namespace demlab::server::ops
