#include "api/payload_cache.hpp"

#include <algorithm>

namespace demlab::server::api {

CachedPayloadAccess::CachedPayloadAccess(std::unique_ptr<PayloadAccess> inner,
                                         std::size_t budget_bytes)
    : inner_(std::move(inner)), budget_(budget_bytes) {}

std::string CachedPayloadAccess::key_of(const std::filesystem::path& file) const {
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    const auto mtime = std::filesystem::last_write_time(file, ec).time_since_epoch().count();
    std::string key = file.string();
    key += '|';
    key += std::to_string(ec ? 0 : size);
    key += '|';
    key += std::to_string(mtime);
    return key;
}

std::vector<DatasetInfo> CachedPayloadAccess::list(const std::filesystem::path& file) {
    return list_for(key_of(file), file);
}

std::vector<DatasetInfo> CachedPayloadAccess::list_for(const std::string& key,
                                                       const std::filesystem::path& file) {
    {
        std::lock_guard lk(mu_);
        if (auto it = lists_.find(key); it != lists_.end()) return it->second;
    }
    auto listing = inner_->list(file);
    std::lock_guard lk(mu_);
    if (lists_.size() > 4096) lists_.clear();  // a bound, not a policy: listings are small
    lists_[key] = listing;
    return listing;
}

Block CachedPayloadAccess::read(const std::filesystem::path& file, const std::string& dataset,
                                std::uint64_t r0, std::uint64_t r1, std::uint64_t c0,
                                std::uint64_t c1) {
    const std::string file_key = key_of(file);
    const std::string key = file_key + "|" + dataset;
    std::shared_ptr<const Block> whole;
    {
        std::lock_guard lk(mu_);
        if (auto it = blocks_.find(key); it != blocks_.end()) {
            whole = it->second.block;
            order_.remove(key);
            order_.push_front(key);
            ++hits_;
        }
    }
    if (!whole) {
        std::uint64_t rows = 0, cols = 1;
        for (const auto& d : list_for(file_key, file)) {
            if (d.path != dataset) continue;
            rows = d.dims.empty() ? 1 : d.dims[0];
            cols = d.dims.size() >= 2 ? d.dims[1] : 1;
        }
        {
            std::lock_guard lk(mu_);
            ++misses_;
        }
        const std::size_t bytes = static_cast<std::size_t>(rows * cols) * sizeof(double);
        if (rows == 0 || bytes > budget_ / 4) return inner_->read(file, dataset, r0, r1, c0, c1);
        whole = std::make_shared<Block>(inner_->read(file, dataset, 0, rows, 0, cols));
        std::lock_guard lk(mu_);
        if (!blocks_.contains(key)) {
            blocks_[key] = {whole, bytes};
            order_.push_front(key);
            bytes_ += bytes;
            while (bytes_ > budget_ && !order_.empty()) {
                const auto victim = blocks_.find(order_.back());
                bytes_ -= victim->second.bytes;
                blocks_.erase(victim);
                order_.pop_back();
            }
        }
    }
    // The slice, cut from the whole dataset (row-major; a 1-D dataset has one column).
    const std::uint64_t cols = whole->dims.size() >= 2 ? whole->dims[1] : 1;
    Block out;
    out.dims = whole->dims.size() >= 2 ? std::vector<std::uint64_t>{r1 - r0, c1 - c0}
                                       : std::vector<std::uint64_t>{r1 - r0};
    out.values.reserve(static_cast<std::size_t>((r1 - r0) * (c1 - c0)));
    for (std::uint64_t i = r0; i < r1; ++i)
        for (std::uint64_t j = c0; j < c1; ++j)
            out.values.push_back(whole->values[static_cast<std::size_t>(i * cols + j)]);
    return out;
}

std::shared_ptr<const RenderedAnswer> CachedPayloadAccess::rendered(const std::string& key) {
    std::lock_guard lk(mu_);
    const auto it = answers_.find(key);
    if (it == answers_.end()) return nullptr;
    answer_order_.splice(answer_order_.begin(), answer_order_, it->second.at);
    ++hits_;
    return it->second.answer;
}

void CachedPayloadAccess::keep_rendered(const std::string& key,
                                        std::shared_ptr<const RenderedAnswer> answer) {
    const std::size_t budget = budget_ / 4;
    const std::size_t bytes = answer->body.size() + key.size();
    if (bytes > budget / 4) return;  // a few large answers would push out everything else
    std::lock_guard lk(mu_);
    if (answers_.contains(key)) return;
    answer_order_.push_front(key);
    answers_[key] = {std::move(answer), answer_order_.begin()};
    answer_bytes_ += bytes;
    while (answer_bytes_ > budget && !answer_order_.empty()) {
        const auto victim = answers_.find(answer_order_.back());
        answer_bytes_ -= victim->second.answer->body.size() + victim->first.size();
        answers_.erase(victim);
        answer_order_.pop_back();
    }
}

std::uint64_t CachedPayloadAccess::hits() const {
    std::lock_guard lk(mu_);
    return hits_;
}

std::uint64_t CachedPayloadAccess::misses() const {
    std::lock_guard lk(mu_);
    return misses_;
}

}  // namespace demlab::server::api
