#pragma once
// Repeated reads of a result's datasets without the HDF5 lock: a result's payload is immutable
// once its job has succeeded, so its dataset list and each decoded dataset are kept (least
// recently used first out, within a byte budget) and slices are cut from memory. 20 concurrent
// readers of one slice serialised on the HDF5 mutex (p99 52-68 ms) before this cache.
//
// Entries are keyed by file, size and modification time, so a payload replaced under the same
// name (a restore, a forced rerun) is read again. A dataset larger than a quarter of the budget
// is not kept: it is read slice by slice from the file, as without the cache.

#include <cstdint>
#include <filesystem>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "api/payload_access.hpp"

namespace demlab::server::api {

class CachedPayloadAccess final : public PayloadAccess {
  public:
    CachedPayloadAccess(std::unique_ptr<PayloadAccess> inner, std::size_t budget_bytes);

    std::vector<DatasetInfo> list(const std::filesystem::path& file) override;
    Block read(const std::filesystem::path& file, const std::string& dataset,
               std::uint64_t row_begin, std::uint64_t row_end, std::uint64_t col_begin,
               std::uint64_t col_end) override;

    /// Rendered answers share the budget's last quarter, least recently used out: rendering a
    /// 50 × 96 slice as JSON cost more than cutting it (20 readers: p99 22 ms, one core free).
    std::shared_ptr<const RenderedAnswer> rendered(const std::string& key) override;
    void keep_rendered(const std::string& key,
                       std::shared_ptr<const RenderedAnswer> answer) override;

    std::uint64_t hits() const;    ///< reads served from memory
    std::uint64_t misses() const;  ///< reads that went to the file

  private:
    struct Entry {
        std::shared_ptr<const Block> block;  // the whole dataset
        std::size_t bytes = 0;
    };
    std::string key_of(const std::filesystem::path& file) const;
    std::vector<DatasetInfo> list_for(const std::string& file_key,
                                      const std::filesystem::path& file);

    std::unique_ptr<PayloadAccess> inner_;
    const std::size_t budget_;
    mutable std::mutex mu_;
    std::map<std::string, std::vector<DatasetInfo>> lists_;  // by file key
    std::map<std::string, Entry> blocks_;                    // by file key + "|" + dataset
    std::list<std::string> order_;                           // most recent first
    std::size_t bytes_ = 0;
    std::uint64_t hits_ = 0, misses_ = 0;
    using AnswerOrder = std::list<std::string>;  // most recent first
    struct KeptAnswer {
        std::shared_ptr<const RenderedAnswer> answer;
        AnswerOrder::iterator at;
    };
    std::map<std::string, KeptAnswer> answers_;
    AnswerOrder answer_order_;
    std::size_t answer_bytes_ = 0;
};

}  // namespace demlab::server::api
