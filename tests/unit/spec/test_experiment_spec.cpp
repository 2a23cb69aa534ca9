// Typed view: load_experiment and parse_experiment.

#include <gtest/gtest.h>

#include "examples.hpp"
#include "spec/canonical.hpp"
#include "spec/codes.hpp"
#include "spec/experiment_spec.hpp"

namespace demlab::spec {
namespace {

using nlohmann::json;

ParseResult load_example(const std::string& name) {
    return load_experiment(test::read_json(test::examples_dir() / "valid" / name));
}

TEST(ExperimentSpec, SeriesIIIExample) {
    const ParseResult r = load_example("series_III_n8.json");
    ASSERT_TRUE(r.problems.empty());
    ASSERT_TRUE(r.spec);
    const ExperimentSpec& s = *r.spec;
    EXPECT_EQ(s.series, Series::III);
    EXPECT_EQ(s.seed, 1u);
    EXPECT_EQ(s.assembly.kind, AssemblyKind::generate);
    EXPECT_EQ(s.assembly.generate.particles, 400);
    EXPECT_EQ(s.assembly.generate.d_max, 1.40);
    EXPECT_TRUE(s.assembly.generate.fire_relaxation);  // FIRE unless asked
    EXPECT_EQ(s.loading.n, 8);
    EXPECT_EQ(s.loading.phi, 0.0);
    EXPECT_EQ(s.loading.gamma_max, 0.005);
    EXPECT_EQ(s.loading.inertial_number, 1e-4);
    EXPECT_FALSE(s.loading.strain_rate);
    EXPECT_FALSE(s.loading.gamma_o);
    EXPECT_FALSE(s.loading.increment);
    EXPECT_EQ(s.material.indentation, 0.0011);
    EXPECT_FALSE(s.material.kn_over_p0);
    EXPECT_EQ(s.outputs.slices, 32);
    EXPECT_EQ(s.numerics.time_step_fraction, 0.3);
    EXPECT_EQ(s.numerics.local_damping, 0.02);
    EXPECT_EQ(s.numerics.body_force.omega_c, 0.5);
    EXPECT_FALSE(s.accuracy);
    EXPECT_EQ(r.hash, spec_hash(r.canonical));
}

TEST(ExperimentSpec, SeriesIIStiffnessAndSortedSnapshots) {
    const ParseResult r = load_example("series_II.json");
    ASSERT_TRUE(r.spec);
    EXPECT_EQ(r.spec->material.kn_over_p0, 1000.0);
    EXPECT_FALSE(r.spec->material.indentation);
    EXPECT_EQ(r.spec->outputs.snapshots, (std::vector<double>{0.0025, 0.005}));
}

TEST(ExperimentSpec, SeriesIVConditions) {
    ParseResult r = load_example("series_IV_condition4.json");
    ASSERT_TRUE(r.spec);
    EXPECT_EQ(r.spec->series, Series::IV);
    EXPECT_EQ(r.spec->loading.condition, 4);
    EXPECT_EQ(r.spec->loading.gamma_o, 0.004);
    EXPECT_FALSE(r.spec->loading.gamma_max);
    ASSERT_TRUE(r.spec->loading.increment);
    EXPECT_EQ(r.spec->loading.increment->gradient_ratio, 0.4);
    EXPECT_FALSE(r.spec->loading.increment->sign);
    r = load_example("series_IV_condition1_unloading.json");
    ASSERT_TRUE(r.spec);
    EXPECT_EQ(r.spec->loading.increment->sign, -1);
    EXPECT_FALSE(r.spec->loading.increment->gradient_ratio);
}

TEST(ExperimentSpec, AccuracyRun) {
    const ParseResult r = load_example("series_I_accuracy.json");
    ASSERT_TRUE(r.spec);
    ASSERT_TRUE(r.spec->accuracy);
    EXPECT_EQ(r.spec->accuracy->sigma21_abs, 0.1);
    EXPECT_FALSE(r.spec->numerics.time_step_fraction);
    EXPECT_FALSE(r.spec->numerics.local_damping);
    EXPECT_FALSE(r.spec->loading.inertial_number);
    EXPECT_FALSE(r.spec->loading.strain_rate);
}

TEST(ExperimentSpec, OtherAssemblySources) {
    json request = {{"series", "I"}, {"seed", 0}, {"label", "imported"}};
    request["assembly"] = {{"import", {{"format", "lammps-data"}, {"content", "text"}}}};
    ParseResult r = load_experiment(request);
    ASSERT_TRUE(r.spec);
    EXPECT_EQ(r.spec->assembly.kind, AssemblyKind::imported);
    EXPECT_EQ(r.spec->assembly.import_format, ImportFormat::lammps_data);
    EXPECT_EQ(r.spec->assembly.import_content, "text");
    EXPECT_EQ(r.spec->label, "imported");
    request["assembly"] = {{"stored", {{"id", std::string(64, '0')}}}};
    r = load_experiment(request);
    ASSERT_TRUE(r.spec);
    EXPECT_EQ(r.spec->assembly.kind, AssemblyKind::stored);
    EXPECT_EQ(r.spec->assembly.stored_id, std::string(64, '0'));
}

TEST(ExperimentSpec, InvalidRequestGivesProblemsAndNoSpec) {
    const ParseResult r = load_experiment(json{{"series", "V"}, {"seed", 0}});
    EXPECT_FALSE(r.spec);
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_EQ(r.problems[0].code, codes::value_not_allowed);
    EXPECT_TRUE(r.hash.empty());
    EXPECT_TRUE(r.canonical.is_null());
}

TEST(ExperimentSpec, ParseRejectsNonCanonicalInput) {
    EXPECT_THROW((void)parse_experiment(json{{"series", "I"}, {"seed", 0}}), SpecError);
    json c = canonicalize_experiment(json{{"series", "I"}, {"seed", 0}});
    EXPECT_NO_THROW((void)parse_experiment(c));
    c["series"] = "V";
    EXPECT_THROW((void)parse_experiment(c), SpecError);
}

TEST(ExperimentSpec, SeriesNames) {
    EXPECT_EQ(to_string(Series::I), "I");
    EXPECT_EQ(to_string(Series::IV), "IV");
}

}  // namespace
}  // namespace demlab::spec
