#pragma once
// Object paths inside a payload ("/profiles/sigma21"). The same rules guard the writer (no odd
// names get into a file) and the reader (the service passes user-supplied paths through here, so
// they must not be able to name anything outside the file's own listing).

#include <string>
#include <string_view>

namespace demlab::store {

/// Longest accepted object path, in characters.
inline constexpr std::size_t kMaxObjectPathLength = 512;

/// Validates `path` and returns it normalised: exactly one leading '/', no trailing '/'.
/// Rules: characters [A-Za-z0-9_./-] only; no empty, "." or ".." components; at most
/// kMaxObjectPathLength characters. "/" (the root) is accepted only when `allow_root`.
/// Throws Error(codes::bad_path) naming the path and the broken rule.
std::string normalize_object_path(std::string_view path, bool allow_root = false);

/// True when normalize_object_path(path, allow_root) would succeed.
bool is_valid_object_path(std::string_view path, bool allow_root = false);

/// Parent of a normalised path: "/a/b" -> "/a", "/a" -> "/".
std::string parent_object_path(const std::string& normalized);

/// Group of snapshot number `index` (0..9999): "/snapshots/0003".
std::string snapshot_group(int index);

}  // namespace demlab::store
