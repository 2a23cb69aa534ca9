#pragma once
// Server-sent events framing (text/event-stream).

#include <cstdint>
#include <string>

#include "api/http_types.hpp"

namespace demlab::server::catalog {
class Catalog;
}

namespace demlab::server::api {

/// "id: <id>\nevent: <type>\ndata: <data>\n\n"; newlines inside data become extra data lines.
std::string sse_frame(std::int64_t id, const std::string& type, const std::string& data);
/// A comment line that keeps proxies from timing the stream out.
std::string sse_keepalive();
/// Reconnection hint in milliseconds.
std::string sse_retry(int ms);

/// What an event stream sends next: the frames of its job's events after its last event.
struct SseBatch {
    std::string frames;     ///< empty when nothing happened since
    bool finished = false;  ///< a terminal state is among them (or the catalog failed): end it
};
/// Reads at most `limit` events of `stream.job_id` after `stream.last_event_id` and advances
/// the latter past them.
SseBatch next_sse_batch(catalog::Catalog& catalog, SseStream& stream, int limit = 200);

}  // namespace demlab::server::api
