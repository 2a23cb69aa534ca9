#pragma once
// floor(x) as an int for |x| < 2^31 (and finite x), exactly: a truncation and a correction. The
// generic x86-64 build (SSE2, no roundsd) expands std::floor into a dozen instructions, which the
// body-force controller's per-particle pass paid twice per particle.

namespace demlab::dem {

inline int floor_int(double x) {
    const int t = static_cast<int>(x);
    return x < static_cast<double>(t) ? t - 1 : t;
}

}  // namespace demlab::dem
