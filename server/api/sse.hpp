#pragma once
// Server-sent events framing (text/event-stream).

#include <cstdint>
#include <string>

namespace demlab::server::api {

/// "id: <id>\nevent: <type>\ndata: <data>\n\n"; newlines inside data become extra data lines.
std::string sse_frame(std::int64_t id, const std::string& type, const std::string& data);
/// A comment line that keeps proxies from timing the stream out.
std::string sse_keepalive();
/// Reconnection hint in milliseconds.
std::string sse_retry(int ms);

}  // namespace demlab::server::api
