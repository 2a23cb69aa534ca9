#pragma once
// What the files that list the report's rows share (claims_moduli.cpp, claims_series_ii_iii.cpp,
// claims_series_i.cpp): the row builders and one function per section. claims.cpp puts the
// sections in order, takes each row over the packings and judges it.

#include <limits>
#include <string>
#include <vector>

#include "reproduce/claims.hpp"

namespace demlab::reproduce::detail {

inline constexpr double inf = std::numeric_limits<double>::infinity();

/// A row with the paper's statement and range, not yet measured.
Claim make_claim(std::string quantity, std::string where, std::string paper, double lo = -inf,
                 double hi = inf);
/// A row measured by `e` (mean, standard error, samples); `samples_text` says what they are.
Claim from_estimate(std::string quantity, std::string where, std::string paper, double lo,
                    double hi, const Estimate& e, std::string samples_text);

// The sections, each appending its rows in the report's order.
void add_small_strain_claims(const Measurements& m, const ScaleSettings& s,
                             std::vector<Claim>& out);
void add_series_iv_claims(const Measurements& m, const ScaleSettings& s, std::vector<Claim>& out);
void add_series_ii_iii_claims(const Measurements& m, const ScaleSettings& s,
                              std::vector<Claim>& out);
void add_series_i_claims(const Measurements& m, const ScaleSettings& s, std::vector<Claim>& out);
void add_series_iii_local_claims(const Measurements& m, const ScaleSettings& s,
                                 std::vector<Claim>& out);
void add_band_model_claims(const Measurements& m, const ScaleSettings& s, std::vector<Claim>& out);

}  // namespace demlab::reproduce::detail
