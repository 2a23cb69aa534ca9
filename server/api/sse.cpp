#include "api/sse.hpp"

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

}  // namespace demlab::server::api
