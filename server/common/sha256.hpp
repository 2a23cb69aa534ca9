#pragma once
// The service's digests (token hashes, payload digests) are demlab::spec's SHA-256: one
// implementation in the project, tested against FIPS 180-4's vectors (tests/unit/spec).
// The cursor MAC is an HMAC from OpenSSL (common/hmac.hpp).

#include "spec/sha256.hpp"

namespace demlab::server {

using spec::sha256_file_hex;
using spec::sha256_hex;
/// Streaming SHA-256 (update any number of times, then final_hex once).
using Sha256Stream = spec::Sha256;

}  // namespace demlab::server
