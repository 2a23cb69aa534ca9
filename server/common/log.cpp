#include "common/log.hpp"

#include <unistd.h>

#include <atomic>
#include <mutex>

#include "common/util.hpp"

namespace demlab::server::log {

namespace {
std::atomic<int> g_level{static_cast<int>(Level::info)};
std::atomic<int> g_format{static_cast<int>(Format::json)};
std::mutex g_mu;
}  // namespace

std::optional<Level> parse_level(std::string_view s) {
    if (s == "debug") return Level::debug;
    if (s == "info") return Level::info;
    if (s == "warn" || s == "warning") return Level::warn;
    if (s == "error") return Level::error;
    return std::nullopt;
}

std::optional<Format> parse_format(std::string_view s) {
    if (s == "json") return Format::json;
    if (s == "text") return Format::text;
    if (s == "auto") return ::isatty(2) ? Format::text : Format::json;
    return std::nullopt;
}

const char* level_name(Level l) {
    switch (l) {
        case Level::debug:
            return "debug";
        case Level::info:
            return "info";
        case Level::warn:
            return "warn";
        case Level::error:
            return "error";
    }
    return "info";
}

void configure(Level min_level, Format format) {
    g_level = static_cast<int>(min_level);
    g_format = static_cast<int>(format);
}

bool enabled(Level l) { return static_cast<int>(l) >= g_level.load(); }

std::string format_line(Format f, std::int64_t ts_ms, Level l, std::string_view event,
                        std::string_view job_id, std::string_view code, std::string_view msg,
                        const nlohmann::json& extra) {
    using nlohmann::json;
    if (f == Format::json) {
        // Fixed keys first, in a fixed order, so lines are easy to read and to grep.
        std::string out = "{\"ts\":" + json(rfc3339(ts_ms)).dump();
        out += ",\"level\":" + json(level_name(l)).dump();
        out += ",\"event\":" + json(std::string(event)).dump();
        out += ",\"job_id\":" +
               (job_id.empty() ? std::string("null") : json(std::string(job_id)).dump());
        out += ",\"code\":" + (code.empty() ? std::string("null") : json(std::string(code)).dump());
        out += ",\"msg\":" +
               json(std::string(msg)).dump(-1, ' ', false, json::error_handler_t::replace);
        if (extra.is_object()) {
            for (const auto& [k, v] : extra.items()) {
                if (k == "ts" || k == "level" || k == "event" || k == "job_id" || k == "code" ||
                    k == "msg") {
                    continue;
                }
                out += "," + json(k).dump() + ":" +
                       v.dump(-1, ' ', false, json::error_handler_t::replace);
            }
        }
        out += "}";
        return out;
    }
    std::string out = rfc3339(ts_ms) + " " + level_name(l) + " " + std::string(event);
    if (!job_id.empty()) out += " job=" + std::string(job_id);
    if (!code.empty()) out += " code=" + std::string(code);
    if (extra.is_object()) {
        for (const auto& [k, v] : extra.items()) {
            out += " " + k + "=" + (v.is_string() ? v.get<std::string>() : v.dump());
        }
    }
    if (!msg.empty()) out += ": " + std::string(msg);
    return out;
}

void write(Level l, std::string_view event, std::string_view msg, std::string_view job_id,
           std::string_view code, const nlohmann::json& extra) {
    if (!enabled(l)) return;
    std::string line = format_line(static_cast<Format>(g_format.load()), now_ms(), l, event, job_id,
                                   code, msg, extra);
    line += '\n';
    std::lock_guard lk(g_mu);
    const char* p = line.data();
    std::size_t left = line.size();
    while (left > 0) {
        ssize_t n = ::write(2, p, left);
        if (n <= 0) break;
        p += n;
        left -= static_cast<std::size_t>(n);
    }
}

}  // namespace demlab::server::log
