#pragma once
// The registered plans (one definition each in series_uniform.cpp, series_iii.cpp and
// series_iv.cpp); series.cpp lists them by name. Internal to src/protocol.

#include "protocol/series.hpp"

namespace demlab::protocol::plans {

const SeriesPlan& series_i();
const SeriesPlan& series_ii();
const SeriesPlan& series_iii();
const SeriesPlan& series_iv();

}  // namespace demlab::protocol::plans
