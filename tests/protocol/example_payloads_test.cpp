// The example specs' payloads, dataset by dataset, against tests/golden/example_payloads.json: a
// change meant to change no result (a refactoring) must leave every dataset's bits and the
// summary's physics as they were. DEMLAB_REGENERATE_GOLDEN=1 rewrites the file after a change
// that is meant to change results (say why in the commit).
#include <gtest/gtest.h>

#include <string>

#include "spec/sha256.hpp"
#include "store/payload_reader.hpp"
#include "support/golden.hpp"
#include "support/run_support.hpp"

namespace {

using nlohmann::json;

// The summary's entries that describe the attempt or the build, not the physics.
const char* const kAttemptKeys[] = {"wall_time_s",
                                    "time_breakdown_s",
                                    "steps_this_attempt",
                                    "neighbour_rebuilds_this_attempt",
                                    "resumed",
                                    "series_iv_prefix_reused",
                                    "series_iv_uniform_stage_steps_reused",
                                    "code_version"};

// The first 16 hex digits of the SHA-256 of a dataset's shape and float64 values.
std::string dataset_digest(const demlab::store::Array& a) {
    std::string bytes;
    for (const auto d : a.dims) bytes += std::to_string(d) + "x";
    bytes.append(reinterpret_cast<const char*>(a.data.data()), a.data.size() * sizeof(double));
    return demlab::spec::sha256_hex(bytes).substr(0, 16);
}

json digest_of_payload(const std::filesystem::path& payload) {
    const auto reader = demlab::store::PayloadReader::open(payload);
    json datasets = json::object();
    for (const auto& info : reader.list())
        datasets[info.path] = dataset_digest(reader.read(info.path));
    json summary = json::parse(reader.string_attribute("/", "summary"));
    for (const char* k : kAttemptKeys) summary.erase(k);
    return {{"datasets", datasets},
            {"summary", demlab::spec::sha256_hex(summary.dump()).substr(0, 16)}};
}

TEST(ExamplePayloads, EveryDatasetOfEveryExampleSpecIsAsStored) {
    json got = json::object();
    for (const char* name :
         {"series_I", "series_I_accuracy", "series_II", "series_III_n8",
          "series_IV_condition1_unloading", "series_IV_condition2", "series_IV_condition4"}) {
        demlab::test::QuietControl control;
        const auto payload = demlab::test::scratch(std::string("golden-") + name);
        demlab::test::run_spec(demlab::test::canonical(demlab::test::example(name)), payload,
                               control);
        got[name] = digest_of_payload(payload);
    }
    const auto golden = demlab::test::golden_file("example_payloads.json", got);
    if (golden.regenerated) GTEST_SKIP() << "regenerated " << golden.path;
    ASSERT_TRUE(golden.stored) << "missing " << golden.path
                               << " (run with DEMLAB_REGENERATE_GOLDEN=1)";
    const json& want = *golden.stored;
    ASSERT_EQ(got.size(), want.size());
    for (const auto& [name, run] : want.items()) {
        const json& mine = got[name];
        EXPECT_EQ(mine["summary"], run["summary"]) << name << ": the summary's physics changed";
        EXPECT_EQ(mine["datasets"].size(), run["datasets"].size()) << name;
        for (const auto& [dataset, digest] : run["datasets"].items()) {
            EXPECT_EQ(mine["datasets"].value(dataset, std::string("(missing)")), digest)
                << name << ": " << dataset << " changed";
        }
    }
}

}  // namespace
