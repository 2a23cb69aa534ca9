#include "api/sse.hpp"

#include <nlohmann/json.hpp>

#include "catalog/catalog.hpp"
#include "catalog/types.hpp"

namespace demlab::server::api {

std::string sse_frame(std::int64_t id, const std::string& type, const std::string& data) {
    std::string out = "id: " + std::to_string(id) + "\nevent: " + type + "\n";
    std::size_t start = 0;
    for (;;) {
        auto nl = data.find('\n', start);
        out += "data: " + data.substr(start, nl == std::string::npos ? nl : nl - start) + "\n";
        if (nl == std::string::npos) break;
        start = nl + 1;
    }
    out += "\n";
    return out;
}

std::string sse_keepalive() { return ": keep-alive\n\n"; }

std::string sse_retry(int ms) { return "retry: " + std::to_string(ms) + "\n\n"; }

SseBatch next_sse_batch(catalog::Catalog& catalog, SseStream& stream, int limit) {
    SseBatch out;
    try {
        for (const auto& e : catalog.events_after(stream.job_id, stream.last_event_id, limit)) {
            out.frames += sse_frame(e.id, e.type, e.data);
            stream.last_event_id = e.id;
            if (e.type == "state") {
                auto d = nlohmann::json::parse(e.data, nullptr, false);
                if (d.is_object() && catalog::is_terminal(d.value("state", ""))) {
                    out.finished = true;
                }
            }
        }
    } catch (const std::exception&) {
        out.finished = true;
    }
    return out;
}

}  // namespace demlab::server::api
