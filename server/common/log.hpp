#pragma once
// Structured event log on stderr: one line per event, JSON (default when stderr is not a
// terminal) or text. Every line carries ts, level, event, job_id, code and msg (job_id and code
// are null when they do not apply); callers may add further fields. Thread-safe; a line is
// written with a single write so lines of different threads never interleave.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace demlab::server::log {

enum class Level { debug = 0, info = 1, warn = 2, error = 3 };
enum class Format { json, text };

/// "debug", "info", "warn", "error" -> Level; nullopt otherwise.
std::optional<Level> parse_level(std::string_view s);
/// "json", "text", "auto" (json unless stderr is a terminal) -> Format; nullopt otherwise.
std::optional<Format> parse_format(std::string_view s);
const char* level_name(Level l);

/// Process-wide settings (default: info, json).
void configure(Level min_level, Format format);
bool enabled(Level l);

/// The line as it would be written (no trailing newline); exposed for tests.
std::string format_line(Format f, std::int64_t ts_ms, Level l, std::string_view event,
                        std::string_view job_id, std::string_view code, std::string_view msg,
                        const nlohmann::json& extra);

/// Writes one event if `l` is enabled. `extra` (an object or null) adds fields.
void write(Level l, std::string_view event, std::string_view msg, std::string_view job_id = {},
           std::string_view code = {}, const nlohmann::json& extra = nullptr);

inline void debug(std::string_view event, std::string_view msg, std::string_view job_id = {},
                  std::string_view code = {}, const nlohmann::json& extra = nullptr) {
    write(Level::debug, event, msg, job_id, code, extra);
}
inline void info(std::string_view event, std::string_view msg, std::string_view job_id = {},
                 std::string_view code = {}, const nlohmann::json& extra = nullptr) {
    write(Level::info, event, msg, job_id, code, extra);
}
inline void warn(std::string_view event, std::string_view msg, std::string_view job_id = {},
                 std::string_view code = {}, const nlohmann::json& extra = nullptr) {
    write(Level::warn, event, msg, job_id, code, extra);
}
inline void error(std::string_view event, std::string_view msg, std::string_view job_id = {},
                  std::string_view code = {}, const nlohmann::json& extra = nullptr) {
    write(Level::error, event, msg, job_id, code, extra);
}

}  // namespace demlab::server::log
