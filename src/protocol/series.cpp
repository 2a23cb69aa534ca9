#include "protocol/series.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "protocol/series_plans.hpp"

namespace demlab::protocol {
namespace {
// An explicit list rather than self-registering statics: the plans live in a static library,
// whose unreferenced objects the linker would drop.
const std::array<const SeriesPlan*, 4>& registry() {
    static const std::array<const SeriesPlan*, 4> plans{&plans::series_i(), &plans::series_ii(),
                                                        &plans::series_iii(), &plans::series_iv()};
    return plans;
}
}  // namespace

double Increment::peak_strain(double k) const { return std::abs(dA) + std::abs(dB) * k; }

const SeriesPlan& series_plan(Series s) {
    for (const SeriesPlan* plan : registry())
        if (plan->id() == s) return *plan;
    throw std::logic_error("series_plan: Series " + std::string(spec::to_string(s)) +
                           " has no registered plan");
}

std::span<const SeriesPlan* const> series_plans() { return registry(); }

}  // namespace demlab::protocol
