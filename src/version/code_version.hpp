#pragma once
// The code version recorded in every payload and keying stored Series IV prefixes:
// "<project version>+<git describe>", with ".<hash of the diff>" after "-dirty" for a tree with
// uncommitted changes. Generated at build time (cmake/code_version.cmake).

namespace demlab {

const char* code_version();

}  // namespace demlab
