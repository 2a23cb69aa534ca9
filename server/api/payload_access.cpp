#include "api/payload_access.hpp"

#include <list>
#include <memory>
#include <mutex>
#include <string>

#include "store/payload_reader.hpp"

namespace demlab::server::api {

namespace {
// HDF5 is serialised by its global lock anyway; one mutex here also covers object
// destruction, which the library's lock does not order against other threads' use.
std::mutex g_hdf5_mu;

// Opening a payload walks every dataset and its attributes: it cost ~6 ms, far more than reading
// a 50 x 96 slice, and each data request opened the file twice (listing, then reading). Final
// payloads never change in place (they appear by rename), so open readers are kept, keyed by path,
// size and modification time (a restored or replaced file gets a new entry).
class ReaderCache {
  public:
    demlab::store::PayloadReader& get(const std::filesystem::path& file) {
        std::error_code ec;
        const auto size = std::filesystem::file_size(file, ec);
        const auto mtime =
            ec ? 0 : std::filesystem::last_write_time(file, ec).time_since_epoch().count();
        const std::string key =
            file.string() + "|" + std::to_string(ec ? 0 : size) + "|" + std::to_string(mtime);
        for (auto it = entries_.begin(); it != entries_.end(); ++it) {
            if (it->key != key) continue;
            entries_.splice(entries_.begin(), entries_, it);  // most recently used first
            return *entries_.front().reader;
        }
        auto reader = std::make_unique<demlab::store::PayloadReader>(
            demlab::store::PayloadReader::open(file));
        entries_.push_front({key, std::move(reader)});
        if (entries_.size() > kCapacity) entries_.pop_back();
        return *entries_.front().reader;
    }

  private:
    static constexpr std::size_t kCapacity = 16;  // open files held
    struct Entry {
        std::string key;
        std::unique_ptr<demlab::store::PayloadReader> reader;
    };
    std::list<Entry> entries_;
};

class StorePayloads final : public PayloadAccess {
  public:
    std::vector<DatasetInfo> list(const std::filesystem::path& file) override {
        std::lock_guard lk(g_hdf5_mu);
        auto& reader = cache_.get(file);
        std::vector<DatasetInfo> out;
        for (const auto& d : reader.list()) {
            out.push_back({d.path, std::vector<std::uint64_t>(d.dims.begin(), d.dims.end()),
                           d.dtype, d.units, d.description});
        }
        return out;
    }
    Block read(const std::filesystem::path& file, const std::string& dataset, std::uint64_t r0,
               std::uint64_t r1, std::uint64_t c0, std::uint64_t c1) override {
        std::lock_guard lk(g_hdf5_mu);
        auto& reader = cache_.get(file);
        auto d =
            reader.read_slice(dataset, static_cast<std::int64_t>(r0), static_cast<std::int64_t>(r1),
                              static_cast<std::int64_t>(c0), static_cast<std::int64_t>(c1));
        Block b;
        b.dims = std::vector<std::uint64_t>(d.dims.begin(), d.dims.end());
        b.values = std::move(d.data);
        return b;
    }

  private:
    ReaderCache cache_;  // guarded by g_hdf5_mu
};
}  // namespace

std::unique_ptr<PayloadAccess> make_payload_access() { return std::make_unique<StorePayloads>(); }

}  // namespace demlab::server::api
