#pragma once
// The CLI's exit codes (its --help footer documents them).

namespace demlab::client {

inline constexpr int k_ok = 0, k_failed = 1, k_cancelled = 2, k_usage = 3;

}  // namespace demlab::client
