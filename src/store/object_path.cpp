#include "store/object_path.hpp"

#include <cstdio>

#include "store/error.hpp"

namespace demlab::store {
namespace {

bool allowed_char(char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.' || c == '/' || c == '-';
}

// Empty string when `path` is acceptable, otherwise the reason.
std::string problem(std::string_view path, bool allow_root) {
    if (path.empty()) return "it is empty";
    if (path.size() > kMaxObjectPathLength) {
        return "it is longer than " + std::to_string(kMaxObjectPathLength) + " characters";
    }
    for (char c : path) {
        if (!allowed_char(c)) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "0x%02x", static_cast<unsigned char>(c));
            return std::string("character ") + buf +
                   " is not allowed (allowed: A-Z a-z 0-9 _ . / -)";
        }
    }
    std::string_view rest = path.front() == '/' ? path.substr(1) : path;
    if (rest.empty()) return allow_root ? "" : "it names the root group, not an object";
    while (true) {
        const auto slash = rest.find('/');
        const std::string_view part = rest.substr(0, slash);
        if (part.empty()) return "it has an empty component (\"//\" or a trailing '/')";
        if (part == "." || part == "..") return "it has a \".\" or \"..\" component";
        if (slash == std::string_view::npos) break;
        rest.remove_prefix(slash + 1);
    }
    return "";
}

}  // namespace

std::string normalize_object_path(std::string_view path, bool allow_root) {
    const std::string why = problem(path, allow_root);
    if (!why.empty()) {
        // Never echo arbitrary bytes back: the path may come from a user.
        std::string shown;
        for (char c : path.substr(0, 80)) shown += allowed_char(c) ? c : '?';
        throw Error(codes::bad_path, "object path '" + shown + "' is invalid: " + why);
    }
    // Built by append: GCC 12 warns falsely (-Wrestrict) about "/" + std::string.
    std::string out;
    out.reserve(path.size() + 1);
    if (path.front() != '/') out.push_back('/');
    out.append(path);
    return out;
}

bool is_valid_object_path(std::string_view path, bool allow_root) {
    return problem(path, allow_root).empty();
}

std::string parent_object_path(const std::string& normalized) {
    const auto slash = normalized.rfind('/');
    if (slash == 0 || slash == std::string::npos) return "/";
    return normalized.substr(0, slash);
}

std::string snapshot_group(int index) {
    if (index < 0 || index > 9999) {
        throw Error(codes::invalid_argument,
                    "snapshot index " + std::to_string(index) + " is outside 0..9999");
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "/snapshots/%04d", index);
    return buf;
}

}  // namespace demlab::store
