#include "jobs/spec_gateway.hpp"

#include <deque>

#include "common/sha256.hpp"

#if DEMLAB_HAVE_SPEC
#include "spec/campaign.hpp"
#include "spec/canonical.hpp"
#include "spec/job_estimate.hpp"
#include "spec/problem.hpp"
#include "spec/validate.hpp"
#endif

namespace demlab::server::jobs {

namespace {

const nlohmann::json* find_key(const nlohmann::json& root, const std::string& key) {
    std::deque<const nlohmann::json*> q{&root};
    while (!q.empty()) {
        const nlohmann::json* cur = q.front();
        q.pop_front();
        if (cur->is_object()) {
            auto it = cur->find(key);
            if (it != cur->end()) return &*it;
            for (const auto& [k, v] : cur->items()) {
                if (v.is_structured()) q.push_back(&v);
            }
        }
    }
    return nullptr;
}

#if DEMLAB_HAVE_SPEC
/// The gateway's contract is an array of problem objects (the router puts the first at the top
/// level and all under "errors"); spec::problems_to_json builds a whole body instead.
nlohmann::json problem_array(const std::vector<demlab::spec::Problem>& problems) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& p : problems) {
        nlohmann::json j;
        demlab::spec::to_json(j, p);
        out.push_back(std::move(j));
    }
    return out;
}

class RealGateway final : public SpecGateway {
  public:
    SpecCheck load_experiment(const nlohmann::json& raw) override {
        SpecCheck out;
        auto problems = demlab::spec::validate_experiment(raw);
        if (!problems.empty()) {
            out.problems = problem_array(problems);
            return out;
        }
        try {
            out.canonical = demlab::spec::canonicalize_experiment(raw);
            out.hash = demlab::spec::spec_hash(*out.canonical);
            const auto cost = demlab::spec::estimate_job(*out.canonical);
            out.particles = cost.particles;
            out.payload_bytes = cost.payload_bytes;
        } catch (const demlab::spec::SpecError& e) {
            out.canonical.reset();
            out.problems = problem_array(e.problems());
        }
        return out;
    }
    std::vector<nlohmann::json> expand_campaign(const nlohmann::json& raw,
                                                nlohmann::json& problems) override {
        std::vector<demlab::spec::Problem> errors;
        auto specs = demlab::spec::expand_campaign(raw, errors);
        if (!errors.empty()) {
            for (auto& p : problem_array(errors)) problems.push_back(p);
            return {};
        }
        return specs;
    }
    bool is_real() const override { return true; }
};
#endif

nlohmann::json standin_problem(const std::string& code, const std::string& pointer,
                               const std::string& detail) {
    return {{"type", "urn:demlab:problem:" + code},
            {"code", code},
            {"title", "Invalid request"},
            {"status", 422},
            {"pointer", pointer},
            {"detail", detail}};
}

/// Sets a dotted path ("loading.n") inside `j`, creating objects on the way.
bool set_dotted(nlohmann::json& j, const std::string& path, const nlohmann::json& v) {
    nlohmann::json* cur = &j;
    std::size_t start = 0;
    for (;;) {
        auto dot = path.find('.', start);
        std::string key = path.substr(start, dot == std::string::npos ? dot : dot - start);
        if (!cur->is_object()) return false;
        if (dot == std::string::npos) {
            (*cur)[key] = v;
            return true;
        }
        cur = &(*cur)[key];
        if (cur->is_null()) *cur = nlohmann::json::object();
        start = dot + 1;
    }
}

/// Stand-in: any object is valid; canonical = the parsed object (nlohmann sorts keys).
class StandInGateway final : public SpecGateway {
  public:
    SpecCheck load_experiment(const nlohmann::json& raw) override {
        SpecCheck out;
        if (!raw.is_object()) {
            out.problems.push_back(standin_problem("demlab.validation.101", "",
                                                   "an experiment must be a JSON object"));
            return out;
        }
        out.canonical = raw;
        out.hash = sha256_hex(raw.dump());
        return out;
    }
    /// Stand-in campaign forms: {"campaign": {"name", "base", "sweep": {"a.b": [..]}}} expanded
    /// as a product (the schema's default mode), or {"campaign": {"experiments": [...]}}.
    std::vector<nlohmann::json> expand_campaign(const nlohmann::json& raw,
                                                nlohmann::json& problems) override {
        const auto& c = raw.at("campaign");
        if (c.is_object() && c.contains("experiments") && c["experiments"].is_array() &&
            !c["experiments"].empty()) {
            return std::vector<nlohmann::json>(c["experiments"].begin(), c["experiments"].end());
        }
        if (!c.is_object() || !c.contains("base") || !c["base"].is_object() ||
            !c.contains("sweep") || !c["sweep"].is_object() || c["sweep"].empty()) {
            problems.push_back(standin_problem("demlab.validation.102", "/campaign",
                                               "a campaign needs base and a non-empty sweep"));
            return {};
        }
        std::vector<nlohmann::json> out{c["base"]};
        for (const auto& [path, values] : c["sweep"].items()) {
            if (!values.is_array() || values.empty()) {
                problems.push_back(standin_problem("demlab.validation.111",
                                                   "/campaign/sweep/" + path,
                                                   "a sweep list must be a non-empty array"));
                return {};
            }
            std::vector<nlohmann::json> next;
            for (const auto& base : out) {
                for (const auto& v : values) {
                    nlohmann::json e = base;
                    if (!set_dotted(e, path, v)) {
                        problems.push_back(standin_problem("demlab.validation.304",
                                                           "/campaign/sweep/" + path,
                                                           "the sweep path runs through a scalar"));
                        return {};
                    }
                    next.push_back(std::move(e));
                }
            }
            out = std::move(next);
        }
        return out;
    }
    bool is_real() const override { return false; }
};

}  // namespace

std::unique_ptr<SpecGateway> make_spec_gateway() {
#if DEMLAB_HAVE_SPEC
    return std::make_unique<RealGateway>();
#else
    return std::make_unique<StandInGateway>();
#endif
}

catalog::IndexFields index_fields(const nlohmann::json& canonical) {
    catalog::IndexFields f;
    if (auto* v = find_key(canonical, "series")) {
        if (v->is_string()) f.series = v->get<std::string>();
        if (v->is_number_integer()) f.series = std::to_string(v->get<std::int64_t>());
    }
    if (auto* v = find_key(canonical, "n"); v && v->is_number_integer())
        f.n = v->get<std::int64_t>();
    if (auto* v = find_key(canonical, "phi"); v && v->is_number()) f.phi = v->get<double>();
    if (auto* v = find_key(canonical, "gamma_o"); v && v->is_number()) {
        f.gamma_o = v->get<double>();
    }
    if (auto* v = find_key(canonical, "condition")) {  // Series IV: an integer 1..5
        if (v->is_string()) f.condition = v->get<std::string>();
        if (v->is_number_integer()) f.condition = std::to_string(v->get<std::int64_t>());
    }
    if (auto* v = find_key(canonical, "seed"); v && v->is_number_integer()) {
        f.seed = v->get<std::int64_t>();
    }
    if (auto it = canonical.find("label"); it != canonical.end() && it->is_string())
        f.label = it->get<std::string>();
    return f;
}

}  // namespace demlab::server::jobs
