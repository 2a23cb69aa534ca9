#pragma once
// Retention: deletes the files (payload, partial payload, checkpoint) of terminal jobs older
// than the configured ages, never those of a pinned job. The catalog rows stay: a purged
// succeeded job keeps its summary, and its payload answers 410 demlab.resource.003.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "catalog/catalog.hpp"
#include "metrics/metrics.hpp"

namespace demlab::server::ops {

/// Parses a retention age flag: "keep" (never delete) or a non-negative number of days
/// (fractions allowed, e.g. 0.5). Returns the age in ms, nullopt for "keep"; throws
/// std::invalid_argument naming `flag` and the allowed values otherwise.
std::optional<std::int64_t> parse_retention_days(const std::string& flag, const std::string& v);

struct SweepReport {
    int jobs = 0;             ///< jobs marked purged in this sweep
    int files = 0;            ///< files deleted
    std::uint64_t bytes = 0;  ///< bytes deleted
};

/// One sweep at `now_ms`: marks expired jobs purged (in the catalog, atomically with the choice)
/// and deletes their files under `data_dir`.
SweepReport sweep(catalog::Catalog& cat, const std::filesystem::path& data_dir,
                  const catalog::RetentionPolicy& policy, std::int64_t now_ms);

/// Runs sweep() every `interval_ms` on its own thread (first sweep right after start).
class RetentionTask {
  public:
    RetentionTask(catalog::Catalog& cat, std::filesystem::path data_dir,
                  catalog::RetentionPolicy policy, std::int64_t interval_ms,
                  metrics::Registry& metrics, std::function<std::int64_t()> clock = nullptr);
    ~RetentionTask();
    void start();
    void stop();

  private:
    void loop();
    catalog::Catalog& cat_;
    std::filesystem::path data_;
    catalog::RetentionPolicy policy_;
    std::int64_t interval_ms_;
    metrics::Registry& metrics_;
    std::function<std::int64_t()> clock_;
    std::mutex mu_;
    std::condition_variable cv_;
    bool stop_ = false;
    std::thread thread_;
};

}  // namespace demlab::server::ops
