#pragma once
// Series IV's increments: Table 1 of the paper in both its forms, the (dA, dB) that a condition
// applies and the (dgamma, dgamma', dgamma'') it imposes where its response is read.

#include "protocol/series.hpp"

namespace demlab::protocol {

/// Increments (dA, dB) of a Series IV condition for wave number k = 2 pi n / l2. Conditions 2
/// and 3 strain the levels away from the reading ones by up to 1/k and 2/k^2 times the driving
/// increment: about 10x and 200x at n = 2 on the 10,020-disk cell, which is why an increment
/// lasts Increment::peak_strain / rate rather than size / rate.
Increment series_iv_increment(const LoadingParams& p, double k);

/// What a Series IV condition imposes at its reading levels (Table 1): dgamma, |dgamma'| D50 and
/// dgamma'' D50^2 there, from series_iv_increment (they do not depend on the wave number).
struct ReadingIncrement {
    double dgamma = 0.0, dgamma_p = 0.0, dgamma_pp = 0.0;
};
ReadingIncrement reading_increment(const LoadingParams& p);

/// Whether a slice centred at phase theta lies on a reading level of sin(theta) = sin_theta: within
/// half_width (half a slice, pi n / slices) of such a level, judged on the phase. Near sin = 1 a
/// test on sin itself (|sin - 1| < sin(half_width)) takes in ~sqrt(4 half_width) radians, where
/// condition 3's dgamma = dA (1 - sin) is no longer stationary.
bool on_reading_level(double theta, double sin_theta, double half_width);

}  // namespace demlab::protocol
