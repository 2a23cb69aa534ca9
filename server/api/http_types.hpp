#pragma once
// Transport-neutral request/response used by the router, so routing and every endpoint can be
// tested without sockets. The Beast session (http/server.cpp) converts to and from these.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace demlab::server::api {

struct ci_less {
    bool operator()(const std::string& a, const std::string& b) const;
};

struct Request {
    std::string method;  ///< "GET", "POST", ...
    std::string target;  ///< raw request target, e.g. "/v1/jobs?state=queued"
    std::map<std::string, std::string, ci_less> headers;
    std::string body;
    std::string remote;  ///< peer address (logging only)

    std::string header(const std::string& name) const;
    /// If-None-Match names `etag` (in a list, or as "*"): the client's copy is current.
    bool if_none_match(const std::string& etag) const;
};

/// After the head, the session streams server-sent events for this job.
struct SseStream {
    std::string job_id;
    std::int64_t last_event_id = 0;
};

/// A body streamed from a file, [begin, begin + length): the front end reads and sends it in
/// chunks, so a download holds a chunk of memory, not the file (8 slow downloads of a 196 MB
/// payload took RSS to 1.57 GB when bodies were strings).
struct FileBody {
    std::filesystem::path path;
    std::uint64_t begin = 0, length = 0;
};

struct Response {
    int status = 200;
    std::vector<std::pair<std::string, std::string>> headers;
    std::string body;
    std::optional<SseStream> sse;
    std::optional<FileBody> file;  ///< instead of body
    std::string route;             ///< route template for metrics, e.g. "/v1/jobs/{id}"

    Response& set(std::string name, std::string value);
    std::string header(const std::string& name) const;
};

/// Path and decoded query parameters of a target ("a=1&a=2" keeps both, in order).
struct Target {
    std::string path;
    std::vector<std::pair<std::string, std::string>> query;
    std::optional<std::string> get(const std::string& key) const;
    std::vector<std::string> all(const std::string& key) const;
};

/// Splits and percent-decodes a request target. Returns nullopt on invalid escapes.
/// Decodes the path and query; nothing when an escape is malformed or a decoded path, key or
/// value is not clean text (is_clean_text): such a target is answered 400 before any handler.
std::optional<Target> parse_target(std::string_view target);
/// Well-formed UTF-8 (shortest forms, no surrogates, at most U+10FFFF) without control
/// characters (CR, LF, NUL, ...): what a decoded path or query value may hold.
bool is_clean_text(std::string_view s);
/// RFC 3986 percent-encoding of everything but the unreserved characters.
std::string percent_encode_component(std::string_view s);
std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space);

}  // namespace demlab::server::api
