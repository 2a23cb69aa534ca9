#include "reproduce/plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

#include "spec/campaign.hpp"
#include "spec/canonical.hpp"

namespace demlab::reproduce {

using nlohmann::json;

namespace {

json generate(const ScaleSettings& s) {
    // The reproduction's packings stay local damping's by default: the reports in docs/ were
    // measured on them, and a spec that names it keeps the identity (and the payloads) it had
    // while it was the default. FIRE's packings (--relaxation fire) have the same e, z and
    // fabric but about twice the small-strain B2 (docs/physics.md): another campaign.
    json g = {{"particles", s.particles},
              {"relaxation", s.fire_relaxation ? "fire" : "local_damping"}};
    // Named only when not the default, so that a campaign's specs (and their payloads) from
    // before the choice keep their identity.
    if (s.paper_cell_height_sizes) g["sizes"] = "paper_cell_height";
    return g;
}

json base_experiment(const ScaleSettings& s, const char* series) {
    return {{"schema_version", 1},
            {"series", series},
            {"seed", s.seeds.front()},
            {"assembly", {{"generate", generate(s)}}},
            {"loading", {{"rate", {{"inertial_number", s.inertial_number}}}}},
            {"outputs",
             {{"profile_interval", s.profile_interval},
              {"timeseries_interval", s.timeseries_interval},
              {"slices", s.slices}}}};
}

json campaign(const std::string& name, json base, json sweep) {
    return {{"schema_version", 1},
            {"campaign",
             {{"name", name},
              {"base", std::move(base)},
              {"sweep", std::move(sweep)},
              {"mode", "product"}}}};
}

std::string fmt(const char* format, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return buf;
}

std::string job_name(const json& spec) {
    const auto& l = spec["loading"];
    const std::string series = spec["series"].get<std::string>();
    std::string name = series;
    if (spec.value("label", "") == kModuliLabel) name = "moduli-" + name;
    if (series == "III")
        name +=
            "-n" + std::to_string(l["n"].get<int>()) + "-phi" + fmt("%.4f", l["phi"].get<double>());
    if (series == "IV") {
        name += "-g" + fmt("%.4f", l["gamma_o"].get<double>()) + "-c" +
                std::to_string(l["condition"].get<int>());
        if (l["increment"].value("hold", false))
            name += "-hold";
        else if (l["increment"].value("uniform_control", false))
            name += "-uniform";
        else if (l["increment"].contains("sign"))
            name += l["increment"]["sign"].get<int>() > 0 ? "p" : "m";
    }
    return name + "-s" + std::to_string(spec["seed"].get<std::int64_t>());
}

// What the assembly cache key depends on (generator input, seed, contact law): jobs equal here
// share one cached packing.
std::string assembly_key(const json& spec) {
    return json{spec["assembly"], spec["seed"], spec["material"]}.dump();
}

// What the runner's Series IV prefix key depends on: the spec without its increment.
json prefix_spec(const json& spec) {
    json c = spec;
    c["loading"].erase("condition");
    c["loading"].erase("increment");
    c.erase("label");
    return c;
}
std::string prefix_key(const json& spec) { return prefix_spec(spec).dump(); }

// What the runner's key of the uniform stage shared across gamma_o depends on: the prefix's spec
// without gamma_o.
std::string uniform_key(const json& spec) {
    json c = prefix_spec(spec);
    c["loading"].erase("gamma_o");
    return c.dump();
}

// Strain of the driving schedule: a Series IV increment lasts the time of its peak strain.
double strain_of(const json& spec, const ScaleSettings& s) {
    const auto& l = spec["loading"];
    if (l.contains("gamma_max")) return l["gamma_max"].get<double>();
    return l.value("gamma_o", 0.0) + s.iv_peak_strain;
}

// Steps per unit strain against the campaign's rate: a job loaded three times slower runs three
// times the steps.
double rate_factor(const json& spec, const ScaleSettings& s) {
    const double rate = spec["loading"]["rate"].value("inertial_number", s.inertial_number);
    return s.inertial_number / rate;
}

}  // namespace

std::vector<json> campaign_requests(const ScaleSettings& s) {
    std::vector<json> out;
    json ii = base_experiment(s, "II");
    ii["loading"]["gamma_max"] = s.gamma_max_ii;
    out.push_back(campaign("Series II: uniform shear", ii, {{"seed", s.seeds}}));

    if (s.gamma_max_i > 0.0) {
        json i = base_experiment(s, "I");
        i["loading"]["gamma_max"] = s.gamma_max_i;
        i["outputs"]["snapshots"] = s.void_strains;
        i["outputs"]["void_cells"] = !s.void_strains.empty();
        i["outputs"]["void_cell_increment"] = s.void_increment;
        out.push_back(campaign("Series I: unconstrained shear", i, {{"seed", s.seeds}}));
    }

    // Series IV: per condition, increments sized to one peak strain, and the hold of the same
    // duration whose dσ21 (the rate-dependent state relaxing) the analysis subtracts from the
    // increments whose reading levels stop straining: conditions 2 and 3 (analysis::needs_hold).
    // Conditions 1, 4 and 5 go on straining them, are read as measured, and have no hold;
    // 4 and 5 have a uniform control instead (their dA alone), which B1 at ±0.4 is read against.
    // The phase centres a slice on every reading level (sin θ = 1 and sin θ = 0 with slices a
    // multiple of 4n): off-centre, condition 3's reading slices would see dγ = dA (1 − cos Δθ).
    json iv = base_experiment(s, "IV");
    // Table 2 reads the increment's baseline and final rows, which are always written, and the
    // uniform stage is Series II's curve; the increment's driving measure is its fraction 0..1,
    // so the campaign's 1e-4 would write a profile row on every step of it (40 MB and ~8 s of a
    // 10 s branch at 10,020 disks).
    iv["outputs"]["profile_interval"] = 0.1;
    iv["outputs"]["timeseries_interval"] = 0.005;
    iv["loading"]["rate"] = {{"inertial_number", s.iv_inertial_number}};
    iv["loading"]["n"] = s.n_iv;
    iv["loading"]["phi"] = phases_for(s, s.n_iv).front();
    for (int condition = 1; condition <= 5; ++condition) {
        json b = iv;
        b["loading"]["condition"] = condition;
        b["loading"]["increment"] = {{"size", iv_increment_size(s, condition)}};
        json sweep = {{"loading.gamma_o", s.gamma_o}, {"seed", s.seeds}};
        // Conditions 1 and 3 have a sign (loading and unloading); 2, 4 and 5 have fixed signs.
        if (condition == 1 || condition == 3) sweep["loading.increment.sign"] = {1, -1};
        out.push_back(campaign("Series IV: condition " + std::to_string(condition), b, sweep));
        if (condition >= 4) {
            // B1 at ±0.4 against the condition's own dA, at its amplitude, rate and duration.
            b["loading"]["increment"]["uniform_control"] = true;
            out.push_back(
                campaign("Series IV: condition " + std::to_string(condition) + "'s uniform control",
                         b, {{"loading.gamma_o", s.gamma_o}, {"seed", s.seeds}}));
        }
        if (condition != 2 && condition != 3) continue;
        b["loading"]["increment"]["hold"] = true;
        out.push_back(campaign("Series IV: condition " + std::to_string(condition) + "'s hold", b,
                               {{"loading.gamma_o", s.gamma_o}, {"seed", s.seeds}}));
    }

    // The small-strain moduli: short runs with fine outputs (scale.hpp), Series II for n = 0 and
    // Series III at the phase that puts slice centres at γ' = 0.
    auto moduli = [&](json e) {
        e["label"] = kModuliLabel;
        e["loading"]["gamma_max"] = 2 * s.small_strain_limit;
        e["outputs"]["profile_interval"] = s.small_strain_limit / 10;
        e["outputs"]["timeseries_interval"] = s.small_strain_limit / 10;
        return e;
    };
    json small_ii = moduli(base_experiment(s, "II"));  // to the widest window of G0's table
    small_ii["loading"]["gamma_max"] =
        std::ranges::max(kModulusWindowFactors) * s.small_strain_limit;
    out.push_back(campaign("Small-strain moduli: Series II", small_ii, {{"seed", s.seeds}}));
    // Series III's moduli runs go as far as Series II's, so that (G0, B2) is fitted at every
    // window of the table.
    json small_iii = moduli(base_experiment(s, "III"));
    small_iii["loading"]["gamma_max"] = small_ii["loading"]["gamma_max"];
    for (int n : s.n_iii) {
        small_iii["loading"]["n"] = n;
        out.push_back(campaign("Small-strain moduli: Series III, n = " + std::to_string(n),
                               small_iii,
                               {{"loading.phi", moduli_phases_for(s, n)}, {"seed", s.seeds}}));
    }

    json iii = base_experiment(s, "III");
    iii["loading"]["gamma_max"] = s.gamma_max_iii;
    // Particle rotations near the end (§5.5): their increments between the two are the spins.
    iii["outputs"]["snapshots"] = {0.96 * s.gamma_max_iii, 0.99 * s.gamma_max_iii};
    for (int n : s.n_iii) {  // the phases depend on n (phases_for): one campaign per shape
        iii["loading"]["n"] = n;
        out.push_back(campaign("Series III: monotonic sinusoid shear, n = " + std::to_string(n),
                               iii, {{"loading.phi", phases_for(s, n)}, {"seed", s.seeds}}));
    }
    return out;
}

Plan make_plan(const ScaleSettings& settings) {
    Plan plan;
    plan.settings = settings;
    for (const auto& request : campaign_requests(settings)) {
        std::vector<spec::Problem> problems;
        const auto members = spec::expand_campaign(request, problems);
        if (members.empty()) {
            json p = json::array();
            for (const auto& x : problems) p.push_back(x);
            throw std::runtime_error("campaign '" + request["campaign"]["name"].get<std::string>() +
                                     "' does not expand: " + p.dump());
        }
        for (const auto& m : members) {
            Job j;
            j.spec = m;
            j.series_name = m.value("label", "") == kModuliLabel ? std::string("moduli")
                                                                 : m["series"].get<std::string>();
            j.name = job_name(m);
            j.strain_work = settings.particles * strain_of(m, settings) * rate_factor(m, settings);
            plan.jobs.push_back(std::move(j));
        }
    }
    // One short job per packing generates it into the cache before anything else uses it; the
    // first branch of each Series IV uniform stage stores that stage for the others. Jobs are
    // listed long-first (II, IV, III), so the long stages start early.
    std::map<std::string, int> assembly_owner, prefix_owner;
    std::vector<Job> primed;
    for (auto& j : plan.jobs) {
        const auto key = assembly_key(j.spec);
        if (assembly_owner.contains(key)) continue;
        assembly_owner.emplace(key, static_cast<int>(primed.size()));
        Job p;
        p.series_name = "assembly";
        p.spec = j.spec;
        p.spec["series"] = "II";
        p.spec["loading"] = {{"gamma_max", settings.profile_interval}};
        p.spec = spec::canonicalize_experiment(p.spec);
        p.name = "assembly-s" + std::to_string(p.spec["seed"].get<std::int64_t>());
        p.strain_work = settings.particles * settings.profile_interval;
        primed.push_back(std::move(p));
    }
    for (auto& j : plan.jobs) primed.push_back(std::move(j));
    plan.jobs = std::move(primed);
    // A stage's owner continues the stage of the next smaller gamma_o: each uniform stage is run
    // once per packing, in pieces, from gamma_o to gamma_o.
    std::map<std::string, std::map<double, int>> stage_owners;  // uniform key -> gamma_o -> job
    for (int i = 0; i < static_cast<int>(plan.jobs.size()); ++i) {
        auto& j = plan.jobs[static_cast<std::size_t>(i)];
        if (j.series_name == "assembly") continue;
        j.after = assembly_owner.at(assembly_key(j.spec));
        if (j.series_name == "IV") {
            const auto [pit, pfirst] = prefix_owner.emplace(prefix_key(j.spec), i);
            if (!pfirst) {
                j.after = pit->second;
                j.strain_work = settings.particles * settings.iv_peak_strain *
                                rate_factor(j.spec, settings);  // the increment alone
            } else if (const double g = j.spec["loading"].value("gamma_o", 0.0); g > 0.0)
                stage_owners[uniform_key(j.spec)].emplace(g, i);
        }
    }
    for (const auto& [key, owners] : stage_owners) {
        const std::pair<const double, int>* before = nullptr;
        for (const auto& owner : owners) {
            if (before) {
                auto& j = plan.jobs[static_cast<std::size_t>(owner.second)];
                j.after = before->second;
                j.strain_work -= settings.particles * before->first * rate_factor(j.spec, settings);
            }
            before = &owner;
        }
    }
    return plan;
}

std::int64_t Plan::count(const std::string& series) const {
    std::int64_t n = 0;
    for (const auto& j : jobs) n += j.series_name == series;
    return n;
}

}  // namespace demlab::reproduce
