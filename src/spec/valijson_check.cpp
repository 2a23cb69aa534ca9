#include "spec/valijson_check.hpp"

#include <map>
#include <mutex>
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>
#include <vector>

#include "spec/schema_walk.hpp"
#include "spec/schemas.hpp"

namespace demlab::spec::detail {
namespace {

/// valijson form of an embedded schema, parsed once. The parsed schema is read-only afterwards
/// and validators only read it, so concurrent validation is safe once it exists.
const valijson::Schema& compiled_schema(std::string_view name) {
    static std::mutex mutex;
    static std::map<std::string, valijson::Schema, std::less<>> cache;
    const std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(name);
    if (it == cache.end()) {
        it = cache.try_emplace(std::string(name)).first;
        valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
        const valijson::adapters::NlohmannJsonAdapter adapter(schema_json(name));
        parser.populateSchema(adapter, it->second);
    }
    return it->second;
}

/// valijson's context ("<root>", "[loading]", "[n]") as a JSON pointer.
std::string context_pointer(const std::vector<std::string>& context) {
    std::string pointer;
    for (const std::string& part : context) {
        if (part.size() >= 2 && part.front() == '[' && part.back() == ']') {
            pointer += "/" + escape_token(part.substr(1, part.size() - 2));
        }
    }
    return pointer;
}

}  // namespace

std::optional<std::pair<std::string, std::string>> valijson_first_error(
    std::string_view name, const nlohmann::json& document) {
    const valijson::Schema& schema = compiled_schema(name);
    valijson::Validator validator(valijson::Validator::kStrongTypes);
    valijson::ValidationResults results;
    const valijson::adapters::NlohmannJsonAdapter target(document);
    if (validator.validate(schema, target, &results)) return std::nullopt;
    valijson::ValidationResults::Error error;
    if (!results.popError(error)) return std::make_pair(std::string(), std::string("invalid"));
    return std::make_pair(context_pointer(error.context), error.description);
}

}  // namespace demlab::spec::detail
