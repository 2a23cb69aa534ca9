#pragma once
// Feeds the catalog writer's synced commits into the metrics registry while it lives. Part of
// the daemon (server/), which may see both layers: metrics/ itself must not include catalog/.

#include "catalog/writer.hpp"
#include "metrics/metrics.hpp"

namespace demlab::server {

/// The catalog outlives the registry in demlabd, so the writer stops calling into the registry
/// (waiting for a call in progress) before this object, declared after both, goes.
class CommitMetrics {
  public:
    CommitMetrics(catalog::Writer& writer, metrics::Registry& reg) : writer_(writer) {
        writer_.on_synced_commit([&reg](const catalog::CommitTiming& t) {
            reg.observe_commit(t.work_s, t.commit_s, t.waits_s);
        });
    }
    ~CommitMetrics() { writer_.on_synced_commit({}); }
    CommitMetrics(const CommitMetrics&) = delete;
    CommitMetrics& operator=(const CommitMetrics&) = delete;

  private:
    catalog::Writer& writer_;
};

}  // namespace demlab::server
