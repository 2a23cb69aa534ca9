// The embedded schemas are the files of proto/schemas, and those follow the project's rules:
// every field described and bounded, every object closed, defaults valid.

#include <gtest/gtest.h>

#include "examples.hpp"
#include "spec/schemas.hpp"
#include "spec/validate.hpp"
#include "spec/valijson_check.hpp"

namespace demlab::spec {
namespace {

using nlohmann::json;

TEST(Schemas, EmbeddedTextIsTheSourceFile) {
    for (const char* name : {"experiment", "campaign", "job", "problem"}) {
        const auto path = std::filesystem::path(DEMLAB_SOURCE_DIR) / "proto" / "schemas" /
                          (std::string(name) + ".schema.json");
        EXPECT_EQ(schema_text(name), test::read_text(path)) << name;
        EXPECT_TRUE(schema_json(name).is_object());
    }
    EXPECT_THROW((void)schema_text("nope"), std::out_of_range);
    EXPECT_THROW((void)schema_json("nope"), std::out_of_range);
}

// Fields that have no default on purpose (required, chosen, or optional without a value).
const std::set<std::string> k_no_default = {"/series",
                                            "/seed",
                                            "/label",
                                            "/accuracy",
                                            "/accuracy/sigma21_abs",
                                            "/loading/n",
                                            "/loading/gamma_o",
                                            "/loading/condition",
                                            "/assembly/stored",
                                            "/assembly/stored/id",
                                            "/assembly/import",
                                            "/assembly/import/format",
                                            "/assembly/import/content",
                                            "/assembly/generate",
                                            "/material/stiffness/kn_over_p0",
                                            "/loading/rate/strain_rate",
                                            "/material/stiffness/indentation",
                                            "/loading/rate/inertial_number"};

void check_node(const json& node, const std::string& pointer, int& fields) {
    const std::string type = node.value("type", "");
    if (type == "object") {
        if (node.contains("properties") || node.contains("oneOf")) {
            if (node.contains("properties")) {
                EXPECT_EQ(node.value("additionalProperties", true), false) << pointer;
            }
        }
        if (node.contains("properties")) {
            for (const auto& [key, child] : node["properties"].items()) {
                const std::string p = pointer + "/" + key;
                ++fields;
                EXPECT_TRUE(child.contains("description")) << p;
                if (!k_no_default.contains(p)) {
                    EXPECT_TRUE(child.contains("default")) << p;
                }
                check_node(child, p, fields);
            }
        }
        if (node.contains("oneOf")) {
            for (const auto& branch : node["oneOf"]) {
                EXPECT_EQ(branch.value("additionalProperties", true), false) << pointer;
                ASSERT_EQ(branch.at("required").size(), 1u) << pointer;
                check_node(branch, pointer, fields);
            }
        }
    } else if (type == "number" || type == "integer") {
        const bool lower = node.contains("minimum") || node.contains("exclusiveMinimum");
        const bool upper = node.contains("maximum") || node.contains("exclusiveMaximum");
        EXPECT_TRUE((lower && upper) || node.contains("const") || node.contains("enum")) << pointer;
    } else if (type == "array") {
        EXPECT_TRUE(node.contains("maxItems")) << pointer;
        check_node(node.at("items"), pointer + "/items", fields);
    }
}

TEST(Schemas, ExperimentFieldsAreDescribedBoundedAndClosed) {
    int fields = 0;
    check_node(schema_json("experiment"), "", fields);
    EXPECT_GE(fields, 50);
}

TEST(Schemas, EveryDefaultIsValid) {
    // A request made of the defaults alone (plus what is required) is valid for each series.
    for (const char* series : {"I", "II"}) {
        EXPECT_TRUE(validate_experiment(json{{"series", series}, {"seed", 0}}).empty()) << series;
    }
}

TEST(Schemas, ValijsonParsesTheCampaignSchema) {
    const json c = {
        {"campaign", {{"name", "x"}, {"base", json::object()}, {"sweep", {{"seed", {1}}}}}}};
    EXPECT_FALSE(detail::valijson_first_error("campaign", c).has_value());
    json bad = c;
    bad["campaign"]["sweep"]["seed"] = json::array();
    EXPECT_TRUE(detail::valijson_first_error("campaign", bad).has_value());
}

}  // namespace
}  // namespace demlab::spec
