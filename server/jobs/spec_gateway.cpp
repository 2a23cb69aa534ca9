#include "jobs/spec_gateway.hpp"

#include <deque>

#include "common/sha256.hpp"

#if DEMLAB_HAVE_SPEC
#include "spec/campaign.hpp"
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
class RealGateway final : public SpecGateway {
public:
    SpecCheck load_experiment(const nlohmann::json& raw) override {
        auto r = demlab::spec::load_experiment(raw);
        SpecCheck out;
        for (const auto& p : r.problems) out.problems.push_back(demlab::spec::to_json(p));
        if (r.problems.empty()) {
            out.canonical = r.canonical;
            out.hash = r.hash;
        }
        return out;
    }
    std::vector<nlohmann::json> expand_campaign(const nlohmann::json& raw,
                                                nlohmann::json& problems) override {
        std::vector<demlab::spec::Problem> errors;
        auto specs = demlab::spec::expand_campaign(raw, errors);
        for (const auto& p : errors) problems.push_back(demlab::spec::to_json(p));
        return specs;
    }
    bool is_real() const override { return true; }
};
#endif

/// Stand-in: any object is valid; canonical = the parsed object (nlohmann sorts keys).
class StandInGateway final : public SpecGateway {
public:
    SpecCheck load_experiment(const nlohmann::json& raw) override {
        SpecCheck out;
        if (!raw.is_object()) {
            out.problems.push_back({{"type", "urn:demlab:problem:demlab.validation.type"},
                                    {"code", "demlab.validation.type"},
                                    {"title", "Wrong type"},
                                    {"status", 422},
                                    {"pointer", ""},
                                    {"detail", "an experiment must be a JSON object"}});
            return out;
        }
        out.canonical = raw;
        out.hash = sha256_hex(raw.dump());
        return out;
    }
    /// Stand-in campaign form: {"campaign": {"name": ..., "experiments": [spec, ...]}}.
    std::vector<nlohmann::json> expand_campaign(const nlohmann::json& raw,
                                                nlohmann::json& problems) override {
        const auto& c = raw.at("campaign");
        if (!c.is_object() || !c.contains("experiments") || !c["experiments"].is_array() ||
            c["experiments"].empty()) {
            problems.push_back({{"type", "urn:demlab:problem:demlab.validation.required"},
                                {"code", "demlab.validation.required"},
                                {"title", "Missing field"},
                                {"status", 422},
                                {"pointer", "/campaign/experiments"},
                                {"detail", "a campaign needs a non-empty experiments array"}});
            return {};
        }
        return std::vector<nlohmann::json>(c["experiments"].begin(), c["experiments"].end());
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
    if (auto* v = find_key(canonical, "n"); v && v->is_number_integer()) f.n = v->get<std::int64_t>();
    if (auto* v = find_key(canonical, "phi"); v && v->is_number()) f.phi = v->get<double>();
    if (auto* v = find_key(canonical, "gamma_o"); v && v->is_number()) {
        f.gamma_o = v->get<double>();
    }
    if (auto* v = find_key(canonical, "condition"); v && v->is_string()) {
        f.condition = v->get<std::string>();
    }
    if (auto* v = find_key(canonical, "seed"); v && v->is_number_integer()) {
        f.seed = v->get<std::int64_t>();
    }
    return f;
}

}  // namespace demlab::server::jobs
