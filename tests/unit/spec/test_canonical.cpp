// Canonical form: defaults, number rule, key order, idempotence; the hash follows meaning only.

#include <gtest/gtest.h>

#include <set>

#include "spec/canonical.hpp"
#include "spec/codes.hpp"
#include "spec/problem.hpp"
#include "spec/sha256.hpp"

namespace demlab::spec {
namespace {

using nlohmann::json;
using ptr = json::json_pointer;

json minimal(const std::string& series = "I") { return {{"series", series}, {"seed", 3}}; }

TEST(Canonical, DefaultsAreFilledAtEveryLevel) {
    const json c = canonicalize_experiment(minimal());
    EXPECT_EQ(c.at("schema_version"), 1);
    EXPECT_EQ(c.at(ptr("/assembly/generate/particles")), 10020);
    EXPECT_EQ(c.at(ptr("/assembly/generate/d_min")), 0.45);
    EXPECT_EQ(c.at(ptr("/assembly/generate/max_unbalanced")), 1e-4);
    EXPECT_EQ(c.at(ptr("/material/friction")), 0.5);
    EXPECT_EQ(c.at(ptr("/material/stiffness")), (json{{"indentation", 0.0011}}));
    EXPECT_EQ(c.at(ptr("/loading/rate")), (json{{"inertial_number", 1e-4}}));
    EXPECT_EQ(c.at(ptr("/loading/sigma22")), -1.0);
    EXPECT_EQ(c.at(ptr("/loading/gamma_max")), 0.05);
    EXPECT_EQ(c.at(ptr("/outputs/snapshots")), json::array());
    EXPECT_EQ(c.at(ptr("/outputs/body_forces")), true);
    EXPECT_EQ(c.at(ptr("/numerics/time_step_fraction")), 0.3);
    EXPECT_EQ(c.at(ptr("/numerics/local_damping")), 0.02);
    EXPECT_EQ(c.at(ptr("/numerics/checkpoint_interval")), 20000);
    EXPECT_EQ(c.at(ptr("/numerics/body_force/zeta")), 0.8);
    EXPECT_FALSE(c.contains("label"));
    EXPECT_FALSE(c.contains("accuracy"));
    // Series I does not use the sinusoid or the increment.
    for (const char* key : {"n", "phi", "gamma_o", "condition", "increment"}) {
        EXPECT_FALSE(c.at("loading").contains(key)) << key;
    }
}

TEST(Canonical, DefaultsFollowSeriesAndCondition) {
    json iii = minimal("III");
    iii["loading"]["n"] = 4;
    json c = canonicalize_experiment(iii);
    EXPECT_EQ(c.at(ptr("/loading/phi")), 0.0);
    EXPECT_TRUE(c.at(ptr("/loading/phi")).is_number_float());
    EXPECT_FALSE(c.at("loading").contains("increment"));

    auto iv = [](int condition) {
        json r = {{"series", "IV"}, {"seed", 1}};
        r["loading"] = {{"n", 2}, {"gamma_o", 0.01}, {"condition", condition}};
        return canonicalize_experiment(r);
    };
    c = iv(1);
    EXPECT_FALSE(c.at("loading").contains("gamma_max"));
    EXPECT_EQ(c.at(ptr("/loading/increment")),
              (json{{"hold", false}, {"sign", 1}, {"size", 1e-3}}));
    c = iv(2);
    EXPECT_EQ(c.at(ptr("/loading/increment")), (json{{"hold", false}, {"size", 1e-3}}));
    c = iv(5);
    EXPECT_EQ(
        c.at(ptr("/loading/increment")),
        (json{
            {"gradient_ratio", 0.4}, {"hold", false}, {"size", 1e-3}, {"uniform_control", false}}));
}

TEST(Canonical, AccuracyLeavesRateTimeStepAndDampingToTheRunner) {
    json r = minimal();
    r["accuracy"] = {{"sigma21_abs", 0.1}};
    const json c = canonicalize_experiment(r);
    EXPECT_FALSE(c.at("loading").contains("rate"));
    EXPECT_FALSE(c.at("numerics").contains("time_step_fraction"));
    EXPECT_FALSE(c.at("numerics").contains("local_damping"));
    EXPECT_TRUE(c.at("numerics").contains("skin"));
}

TEST(Canonical, OtherAssemblyChoicesGetNoGenerateDefaults) {
    json r = minimal();
    r["assembly"] = {{"stored", {{"id", std::string(64, 'f')}}}};
    const json c = canonicalize_experiment(r);
    EXPECT_EQ(c.at("assembly"), r.at("assembly"));
}

TEST(Canonical, NumberFieldsAreDoublesAndIntegerFieldsIntegers) {
    json r = minimal();
    r["material"]["friction"] = 1;
    r["assembly"]["generate"]["particles"] = 400u;
    const json c = canonicalize_experiment(r);
    EXPECT_TRUE(c.at(ptr("/material/friction")).is_number_float());
    EXPECT_TRUE(c.at(ptr("/assembly/generate/particles")).is_number_integer());
    EXPECT_TRUE(c.at("seed").is_number_integer());
    const std::string text = canonical_dump(c);
    EXPECT_NE(text.find("\"friction\":1.0"), std::string::npos) << text;
    EXPECT_NE(text.find("\"particles\":400,"), std::string::npos) << text;
}

TEST(Canonical, DumpIsCompactSortedAndShortest) {
    const json j = json::parse(R"({"b": 1.0, "a": [1, 2.5, 1e-5, 0.1, 100000000000000000000.0],
                                   "c": {"z": true, "y": null, "x": "é\n"}})");
    EXPECT_EQ(
        canonical_dump(j),
        "{\"a\":[1,2.5,1e-05,0.1,1e+20],\"b\":1.0,\"c\":{\"x\":\"é\\n\",\"y\":null,\"z\":true}}");
    EXPECT_EQ(spec_hash(j), sha256_hex(canonical_dump(j)));
}

TEST(Canonical, InvalidRequestThrowsSpecErrorWithProblems) {
    json r = minimal();
    r["loading"]["n"] = 2;
    try {
        (void)canonicalize_experiment(r);
        FAIL() << "expected SpecError";
    } catch (const SpecError& e) {
        ASSERT_EQ(e.problems().size(), 1u);
        EXPECT_EQ(e.problems()[0].code, codes::field_not_for_series);
        EXPECT_NE(std::string(e.what()).find("/loading/n"), std::string::npos);
    }
}

TEST(Hash, IgnoresKeyOrderWhitespaceAndSpelledOutDefaults) {
    const json a =
        json::parse(R"({"series":"II","seed":5,"material":{"friction":0.3,"kt_over_kn":1}})");
    const json b = json::parse(R"(
        { "material" : { "kt_over_kn" : 1.0 ,
                         "friction" : 0.30 },
          "seed" : 5, "series" : "II",
          "assembly": {"generate": {"particles": 10020}},
          "outputs": {"snapshots": []}, "schema_version": 1 })");
    EXPECT_EQ(spec_hash(canonicalize_experiment(a)), spec_hash(canonicalize_experiment(b)));
}

TEST(Hash, SignedZeroAndSnapshotOrderDoNotMatter) {
    json a = {{"series", "III"}, {"seed", 1}, {"loading", {{"n", 2}, {"phi", 0}}}};
    json b = {{"series", "III"}, {"seed", 1}, {"loading", {{"n", 2}, {"phi", -0.0}}}};
    a["outputs"]["snapshots"] = {0.01, 0.002};
    b["outputs"]["snapshots"] = {0.002, 0.01};
    EXPECT_EQ(spec_hash(canonicalize_experiment(a)), spec_hash(canonicalize_experiment(b)));
}

TEST(Hash, ChangesWhenAnySingleValueChanges) {
    json base = {{"series", "III"}, {"seed", 1}, {"loading", {{"n", 4}}}};
    const std::string base_hash = spec_hash(canonicalize_experiment(base));
    const std::vector<std::pair<std::string, json>> changes = {
        {"/seed", 2},
        {"/label", "x"},
        {"/loading/n", 5},
        {"/loading/phi", 0.5},                    // default-filled
        {"/loading/gamma_max", 0.0500001},        // default-filled, tiny change
        {"/assembly/generate/particles", 10021},  // nested default-filled
        {"/material/stiffness", json{{"indentation", 0.0012}}},
        {"/numerics/body_force/zeta", 0.9},  // two levels of defaults
        {"/numerics/body_force/tracking_time", 2.0},
        {"/assembly/generate/relaxation", "local_damping"},
        {"/outputs/contact_forces", true},
        {"/outputs/snapshots", json::array({0.01})},
    };
    std::set<std::string> hashes{base_hash};
    for (const auto& [pointer, value] : changes) {
        json changed = base;
        changed[ptr(pointer)] = value;
        const std::string h = spec_hash(canonicalize_experiment(changed));
        EXPECT_NE(h, base_hash) << pointer;
        hashes.insert(h);
    }
    EXPECT_EQ(hashes.size(), changes.size() + 1);
}

TEST(Hash, IsSha256OfTheCanonicalTextWithoutTheLaterFieldsAtTheirEarlierValues) {
    const json c = canonicalize_experiment(minimal("II"));
    const std::string h = spec_hash(c);
    EXPECT_EQ(h.size(), 64u);
    json identity = c;  // relaxation "fire" (the default) is not its earlier value: kept
    identity["assembly"]["generate"].erase("sizes");
    identity["numerics"]["body_force"].erase("tracking_time");
    EXPECT_EQ(h, sha256_hex(canonical_dump(identity)));
    EXPECT_EQ(h, spec_hash(canonicalize_experiment(c)));
}

// A field added after jobs were stored (assembly.generate.relaxation and sizes,
// body_force.tracking_time) does not change the identity of a spec that holds the value every
// job had before the field existed: a payload written then is still the result of today's spec
// (reproduce --reuse-payloads reads it back instead of running it again), while any other value
// is another job. A default changed since (relaxation, local damping's until 2026-12-25, FIRE's
// now) is such another value: the spec that names local damping keeps the old identity, and the
// one that leaves it out is a new job on a new packing.
TEST(Hash, AFieldAddedLaterKeepsTheIdentityOfSpecsAtItsEarlierValue) {
    const json today = canonicalize_experiment(minimal("II"));
    ASSERT_EQ(today.at("assembly").at("generate").at("relaxation"), "fire");
    ASSERT_EQ(today.at("numerics").at("body_force").at("tracking_time"), 3.0);
    ASSERT_EQ(today.at("assembly").at("generate").at("sizes"), "power_law");
    json damped = minimal("II");
    damped["assembly"]["generate"]["relaxation"] = "local_damping";
    const json then = canonicalize_experiment(damped);
    json before = then;  // as the canonical form was before any of them existed
    before["assembly"]["generate"].erase("relaxation");
    before["assembly"]["generate"].erase("sizes");
    before["numerics"]["body_force"].erase("tracking_time");
    EXPECT_EQ(spec_hash(before), spec_hash(then));
    EXPECT_NE(spec_hash(today), spec_hash(then));
    json slower = minimal("II");
    slower["numerics"]["body_force"]["tracking_time"] = 1.0;
    EXPECT_NE(spec_hash(canonicalize_experiment(slower)), spec_hash(today));
    json taller = minimal("II");
    taller["assembly"]["generate"]["sizes"] = "paper_cell_height";
    EXPECT_NE(spec_hash(canonicalize_experiment(taller)), spec_hash(today));
}

}  // namespace
}  // namespace demlab::spec
