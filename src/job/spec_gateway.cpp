#include "job/spec_gateway.hpp"

#include "spec/campaign.hpp"
#include "spec/canonical.hpp"
#include "spec/job_estimate.hpp"
#include "spec/problem.hpp"
#include "spec/validate.hpp"

namespace demlab::job {
namespace {

/// The gateway's contract is an array of problem objects (the router puts the first at the top
/// level and all under "errors"); spec::problems_to_json builds a whole body instead.
nlohmann::json problem_array(const std::vector<spec::Problem>& problems) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& p : problems) {
        nlohmann::json j;
        spec::to_json(j, p);
        out.push_back(std::move(j));
    }
    return out;
}

class SpecModuleGateway final : public SpecGateway {
  public:
    SpecCheck load_experiment(const nlohmann::json& raw) override {
        SpecCheck out;
        auto problems = spec::validate_experiment(raw);
        if (!problems.empty()) {
            out.problems = problem_array(problems);
            return out;
        }
        try {
            out.canonical = spec::canonicalize_experiment(raw);
            out.hash = spec::spec_hash(*out.canonical);
            const auto cost = spec::estimate_job(*out.canonical);
            out.particles = cost.particles;
            out.payload_bytes = cost.payload_bytes;
        } catch (const spec::SpecError& e) {
            out.canonical.reset();
            out.problems = problem_array(e.problems());
        }
        return out;
    }
    std::vector<nlohmann::json> expand_campaign(const nlohmann::json& raw,
                                                nlohmann::json& problems) override {
        std::vector<spec::Problem> errors;
        auto specs = spec::expand_campaign(raw, errors);
        if (!errors.empty()) {
            for (auto& p : problem_array(errors)) problems.push_back(p);
            return {};
        }
        return specs;
    }
};

}  // namespace

std::unique_ptr<SpecGateway> make_spec_gateway() { return std::make_unique<SpecModuleGateway>(); }

}  // namespace demlab::job
