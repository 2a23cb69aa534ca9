#include "jobs/index_fields.hpp"

#include "spec/experiment_spec.hpp"

namespace demlab::server::jobs {

catalog::IndexFields index_fields(const nlohmann::json& canonical) {
    const spec::ExperimentSpec s = spec::parse_experiment(canonical);
    catalog::IndexFields f;
    f.series = std::string(spec::to_string(s.series));
    if (s.loading.n) f.n = *s.loading.n;
    f.phi = s.loading.phi;
    f.gamma_o = s.loading.gamma_o;
    if (s.loading.condition) f.condition = std::to_string(*s.loading.condition);
    f.seed = static_cast<std::int64_t>(s.seed);
    f.label = s.label;
    return f;
}

}  // namespace demlab::server::jobs
