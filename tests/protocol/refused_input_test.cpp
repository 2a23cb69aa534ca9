// Input the core must refuse rather than run wrongly: an imported packing with coincident centres
// (its equilibration wrote NaN positions and the neighbour search faulted, SIGSEGV), and a stored
// packing asked to run at another contact stiffness than it was made with (it ran with its own and
// the payload recorded the spec's). And an import's equilibration honours a cancel (it ran unseen
// and deaf to one).
#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include "assembly/io.hpp"
#include "spec/codes.hpp"
#include "store/payload_reader.hpp"
#include "support/run_support.hpp"
#include "support/test_assembly.hpp"

using namespace demlab;

namespace {
// A 6 x 6 lattice of touching disks in a 6 x 6 cell, as xyr text, with the disks of `moved`
// (index from 0) put elsewhere.
std::string lattice_xyr(const std::map<int, std::pair<double, double>>& moved) {
    std::ostringstream out;
    out.precision(17);
    out << "# demlab xyr 1\nbox 6 6 0\nparticles 36\n";
    for (int k = 0; k < 36; ++k) {
        const auto it = moved.find(k);
        const double px = it != moved.end() ? it->second.first : (k % 6) + 0.5;
        const double py = it != moved.end() ? it->second.second : (k / 6) + 0.5;
        out << px << ' ' << py << ' ' << (0.5 + 0.01 * (k % 3)) << '\n';
    }
    return out.str();
}

nlohmann::json import_spec(const std::string& xyr) {
    nlohmann::json spec = test::example("series_I");
    spec["assembly"] = {{"import", {{"format", "xyr"}, {"content", xyr}}}};
    spec["loading"]["gamma_max"] = 0.001;
    spec["outputs"].erase("snapshots");
    return spec;
}

std::string refusal_of(const nlohmann::json& spec, std::string* message = nullptr) {
    test::QuietControl c;
    try {
        test::run_spec(test::canonical(spec), test::scratch("refused"), c);
    } catch (const run::RunError& e) {
        if (message) *message = e.what();
        return e.code();
    }
    return "";
}
}  // namespace

TEST(RefusedInput, CoincidentCentresAreNamedInsteadOfCrashing) {
    // Disk 8 on disk 15's centre, and disks 1 and 6 0.07 apart across the periodic seam.
    for (const auto& [text, pair] :
         {std::pair{lattice_xyr({{7, {2.5, 2.5}}}), std::string("disks 8 and 15")},
          std::pair{lattice_xyr({{0, {0.05, 0.5}}, {5, {5.98, 0.5}}}),
                    std::string("disks 1 and 6")}}) {
        EXPECT_THROW(assembly::refuse_coincident_centres(assembly::from_xyr(text)),
                     std::invalid_argument);
        std::string message;
        EXPECT_EQ(refusal_of(import_spec(text), &message), spec::codes::import_unreadable);
        EXPECT_NE(message.find(pair), std::string::npos) << message;
    }
    // A real packing, with pairs across every side of its cell, passes.
    const auto sim = test::small_assembly(400, 7);
    EXPECT_NO_THROW(assembly::refuse_coincident_centres(assembly::from_xyr(assembly::to_xyr(sim))));
}

TEST(RefusedInput, AStoredPackingRunsOnlyAtTheStiffnessItWasMadeWith) {
    test::QuietControl c;
    nlohmann::json made = test::example("series_I");
    made["loading"]["gamma_max"] = 0.0005;
    made["outputs"].erase("snapshots");
    const auto r = test::run_spec(test::canonical(made), test::scratch("stored_source"), c);
    const double kn = r.summary["kn_over_p0"].get<double>();
    nlohmann::json stored = made;
    stored["assembly"] = {{"stored", {{"id", r.summary["assembly_id"]}}}};
    stored["material"]["stiffness"] = {{"kn_over_p0", kn}};
    EXPECT_EQ(refusal_of(stored), "");  // its own stiffness: runs
    std::string message;
    stored["material"]["stiffness"] = {{"kn_over_p0", 2.0 * kn}};
    EXPECT_EQ(refusal_of(stored, &message), spec::codes::schema_violation);
    EXPECT_NE(message.find("/material/stiffness/kn_over_p0"), std::string::npos) << message;
    stored["material"]["stiffness"] = {{"kn_over_p0", kn}};
    stored["material"]["kt_over_kn"] = 0.5;
    EXPECT_EQ(refusal_of(stored, &message), spec::codes::schema_violation);
    EXPECT_NE(message.find("/material/kt_over_kn"), std::string::npos) << message;
    stored["material"].erase("kt_over_kn");
    stored["material"]["stiffness"] = {{"indentation", 0.01}};
    EXPECT_EQ(refusal_of(stored, &message), spec::codes::schema_violation);
    EXPECT_NE(message.find("/material/stiffness/indentation"), std::string::npos) << message;
}

// A run outside the quasi-static regime goes on but says so, naming the field.
TEST(RefusedInput, ARunOutsideTheQuasiStaticRegimeCarriesAWarning) {
    struct Notices : test::QuietControl {
        void on_notice(const std::string& m) override { seen.push_back(m); }
        std::vector<std::string> seen;
    };
    nlohmann::json spec = test::example("series_I");
    spec["loading"]["gamma_max"] = 0.0005;
    spec["outputs"].erase("snapshots");
    Notices quiet;
    const auto ok = test::run_spec(test::canonical(spec), test::scratch("regime_ok"), quiet);
    EXPECT_TRUE(ok.summary["warnings"].empty()) << ok.summary["warnings"].dump();
    spec["loading"]["rate"] = {{"inertial_number", 0.01}};
    Notices fast;
    const auto r = test::run_spec(test::canonical(spec), test::scratch("regime_fast"), fast);
    ASSERT_EQ(r.summary["warnings"].size(), 1u);
    EXPECT_NE(r.summary["warnings"][0].get<std::string>().find("/loading/rate"), std::string::npos);
    ASSERT_EQ(fast.seen.size(), 1u);
}

// An imported packing counts against the server's particle limit (it bypassed it), before its
// equilibration.
TEST(RefusedInput, AnImportAboveTheParticleLimitIsRefused) {
    const std::string text = lattice_xyr({});  // 36 disks
    run::Options o;
    o.payload = test::scratch("import_limit");
    o.max_particles = 35;
    test::QuietControl c;
    try {
        run::execute(test::canonical(import_spec(text)), o, c);
        FAIL() << "an import of 36 disks ran under a limit of 35";
    } catch (const run::RunError& e) {
        EXPECT_EQ(e.code(), spec::codes::too_many_particles);
        EXPECT_NE(std::string(e.what()).find("/assembly/import/content: 36 disks"),
                  std::string::npos)
            << e.what();
    }
    o.max_particles = 36;
    o.payload = test::scratch("import_limit_ok");
    EXPECT_NO_THROW(run::execute(test::canonical(import_spec(text)), o, c));
}

// The equilibration of an imported packing reports its progress and honours a cancel where it is:
// it had no progress callback, so a cancel (or a drain) waited for up to 5e6 steps of it, and then
// for the shear's first poll, which wrote a checkpoint of a run that never began.
TEST(ImportedAssembly, ACancelDuringItsEquilibrationEndsItThere) {
    test::QuietControl control;
    control.cancel = true;
    const auto payload = test::scratch("cancel_in_import");
    run::Options o;
    o.payload = payload;  // no assembly cache: an equilibration cached by another test is not read
    try {
        run::execute(test::canonical(import_spec(lattice_xyr({}))), o, control);
        FAIL() << "the run was not cancelled";
    } catch (const run::Cancelled&) {
        EXPECT_EQ(control.experiment_reports, 0) << "cancelled only once shearing";
        EXPECT_FALSE(std::filesystem::exists(payload.string() + ".ckpt"))
            << "cancelled only once shearing";
    }
}

// An imported file is equilibrated at p0 with the spec's material before the test; the result is
// cached, so the next job on the same file and material (a campaign's) starts from it and makes
// the same payload, while another material equilibrates again.
TEST(ImportedAssembly, TheEquilibratedPackingIsCachedForTheNextJobOfTheSameFileAndMaterial) {
    const auto cache =
        std::filesystem::path(DEMLAB_TEST_CACHE) / ("import-cache-" + std::to_string(::getpid()));
    std::filesystem::remove_all(cache);
    auto run_import = [&](const nlohmann::json& spec, const std::string& name) {
        test::QuietControl control;
        run::Options o;
        o.payload = test::scratch(name);
        o.assembly_cache = cache;
        run::execute(test::canonical(spec), o, control);
        return std::pair{o.payload, control.reports - control.experiment_reports};
    };
    const nlohmann::json spec = import_spec(lattice_xyr({}));
    const auto [first, first_equilibration] = run_import(spec, "import_first");
    const auto [second, second_equilibration] = run_import(spec, "import_second");
    EXPECT_GT(first_equilibration, 0);
    EXPECT_EQ(second_equilibration, 0) << "the second job equilibrated the file again";
    const auto a = store::PayloadReader::open(first), b = store::PayloadReader::open(second);
    std::size_t compared = 0;
    for (const auto& d : a.list()) {
        EXPECT_EQ(a.read(d.path).data, b.read(d.path).data) << d.path;
        ++compared;
    }
    EXPECT_GT(compared, 20u);
    EXPECT_EQ(nlohmann::json::parse(a.string_attribute("/", "summary"))["assembly_id"],
              nlohmann::json::parse(b.string_attribute("/", "summary"))["assembly_id"]);
    nlohmann::json other = spec;
    other["material"]["friction"] = 0.3;
    EXPECT_GT(run_import(other, "import_other_material").second, 0);
    std::filesystem::remove_all(cache);
}
