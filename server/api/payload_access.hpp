#pragma once
// Read access to result payloads (HDF5) for the data endpoint, over demlab::store::PayloadReader.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace demlab::server::api {

struct DatasetInfo {
    std::string path;
    std::vector<std::uint64_t> dims;
    std::string dtype, units, description;
};

/// A 1-D or 2-D block of numbers (row-major), after slicing.
struct Block {
    std::vector<std::uint64_t> dims;  ///< 1 or 2 entries
    std::vector<double> values;
};

/// The body of an answer made from an immutable payload, with its content type.
struct RenderedAnswer {
    std::string content_type, body;
};

class PayloadAccess {
  public:
    virtual ~PayloadAccess() = default;
    /// An answer kept earlier under `key` (which must name the payload's content and the whole
    /// request: hash, dataset, slice, format), or null. The default keeps none.
    virtual std::shared_ptr<const RenderedAnswer> rendered(const std::string& key) {
        (void)key;
        return nullptr;
    }
    virtual void keep_rendered(const std::string& key,
                               std::shared_ptr<const RenderedAnswer> answer) {
        (void)key, (void)answer;
    }
    virtual std::vector<DatasetInfo> list(const std::filesystem::path& file) = 0;
    /// rows/cols are half-open [begin, end) ranges already validated against dims.
    virtual Block read(const std::filesystem::path& file, const std::string& dataset,
                       std::uint64_t row_begin, std::uint64_t row_end, std::uint64_t col_begin,
                       std::uint64_t col_end) = 0;
};

/// The store-backed implementation.
std::unique_ptr<PayloadAccess> make_payload_access();

}  // namespace demlab::server::api
