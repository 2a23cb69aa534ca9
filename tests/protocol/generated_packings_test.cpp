// A packing's id names what made it (run::generated_assembly_id): a cache file found under an id
// must be the packing the generator makes today from those parameters, or a lab whose cache
// holds an old file and a fresh machine run the same request on different packings. This test
// makes small packings along each path of the generator (the indentation calibration, an
// explicit stiffness, stiffening in stages, FIRE, the paper's cell-height sizes) and compares
// their bits with tests/golden/generated_packings.json under their ids. When the generator's
// bits change, raise kAssemblyRecipe (src/run/assembly_source.cpp), which changes every id, and
// regenerate the file with DEMLAB_REGENERATE_GOLDEN=1.
#include <gtest/gtest.h>

#include <string>

#include "run/assembly_source.hpp"
#include "spec/sha256.hpp"
#include "support/golden.hpp"
#include "support/run_support.hpp"

namespace {

using nlohmann::json;

// The first 16 hex digits of the SHA-256 of the packing's cell and disks, by particle id, its
// contact law and time step, and its contact stress (which carries the tangential springs).
std::string packing_digest(const demlab::dem::Simulation& sim) {
    std::vector<double> v(3 * sim.size());
    for (std::size_t i = 0; i < sim.size(); ++i) {
        const auto k = 3 * static_cast<std::size_t>(sim.ids()[i]);
        v[k] = sim.position(i).x;
        v[k + 1] = sim.position(i).y;
        v[k + 2] = sim.radius(i);
    }
    v.push_back(sim.cell().l1());
    v.push_back(sim.cell().l2());
    const demlab::dem::Stress& stress = sim.contact_stress();
    for (const double x : {sim.contact_law().kn, sim.contact_law().kt, sim.contact_law().friction,
                           sim.dt(), stress.s11, stress.s12, stress.s21, stress.s22})
        v.push_back(x);
    return demlab::spec::sha256_hex(
               std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double)))
        .substr(0, 16);
}

json packing_spec(const json& generate, const json& material) {
    json s = demlab::test::example("series_I");
    s["assembly"] = {{"generate", generate}};
    s.erase("material");
    if (!material.is_null()) s["material"] = material;
    return demlab::test::canonical(s);
}

TEST(GeneratedPackings, ThePackingsOfTheseIdsAreStillTheOnesStored) {
    // Local damping's packings under the ids they had while it was the default (named here, as
    // the reproduction names it), and FIRE's, the default since, along the same paths.
    const json damped = {{"particles", 100}, {"relaxation", "local_damping"}};
    const json fire = {{"particles", 100}};
    const json stiff = {{"stiffness", {{"kn_over_p0", 1e4}}}};
    const auto taller = [](json g) {
        g["sizes"] = "paper_cell_height";
        return g;
    };
    const json cases = {
        {"calibrated", packing_spec(damped, nullptr)},
        {"kn_1000", packing_spec(damped, {{"stiffness", {{"kn_over_p0", 1000}}}})},
        {"kn_1e4_stiffened", packing_spec(damped, stiff)},
        {"fire", packing_spec(fire, nullptr)},
        {"paper_cell_height", packing_spec(taller(damped), nullptr)},
        {"fire_kn_1e4_stiffened", packing_spec(fire, stiff)},
        {"fire_paper_cell_height", packing_spec(taller(fire), nullptr)},
    };
    json got = json::object();
    for (const auto& [name, canonical] : cases.items()) {
        SCOPED_TRACE(name);
        const auto spec = demlab::spec::parse_experiment(canonical);
        const auto made = demlab::run::prepare_assembly(spec, "", 1, nullptr);
        got[name] = {{"id", made.id}, {"packing", packing_digest(made.sim)}};
    }
    const auto golden = demlab::test::golden_file("generated_packings.json", got);
    if (golden.regenerated) GTEST_SKIP() << "regenerated " << golden.path;
    ASSERT_TRUE(golden.stored) << "missing " << golden.path
                               << " (run with DEMLAB_REGENERATE_GOLDEN=1)";
    const json& want = *golden.stored;
    ASSERT_EQ(want.size(), got.size()) << "regenerate " << golden.path << " for the cases added";
    for (const auto& [name, stored] : want.items()) {
        ASSERT_TRUE(got.contains(name)) << name;
        if (got[name]["id"] != stored["id"]) {
            ADD_FAILURE() << name << ": the id changed (" << stored["id"] << " -> "
                          << got[name]["id"] << "): regenerate " << golden.path
                          << " with DEMLAB_REGENERATE_GOLDEN=1";
            continue;
        }
        EXPECT_EQ(got[name]["packing"], stored["packing"])
            << name << ": the generator makes another packing under the same id " << stored["id"]
            << ": raise kAssemblyRecipe in src/run/assembly_source.cpp";
    }
}

}  // namespace
