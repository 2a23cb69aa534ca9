#include "api/payload_access.hpp"

#include <mutex>

#if DEMLAB_HAVE_STORE
#include "store/payload_reader.hpp"
#endif

namespace demlab::server::api {

#if DEMLAB_HAVE_STORE
namespace {
// HDF5 is serialised by its global lock anyway; one mutex here also covers object
// destruction, which the library's lock does not order against other threads' use.
std::mutex g_hdf5_mu;

class StorePayloads final : public PayloadAccess {
  public:
    std::vector<DatasetInfo> list(const std::filesystem::path& file) override {
        std::lock_guard lk(g_hdf5_mu);
        auto reader = demlab::store::PayloadReader::open(file);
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
        auto reader = demlab::store::PayloadReader::open(file);
        auto d = reader.read_slice(dataset, static_cast<std::int64_t>(r0),
                                   static_cast<std::int64_t>(r1), static_cast<std::int64_t>(c0),
                                   static_cast<std::int64_t>(c1));
        Block b;
        b.dims = std::vector<std::uint64_t>(d.dims.begin(), d.dims.end());
        b.values = std::move(d.data);
        return b;
    }
};
}  // namespace

std::unique_ptr<PayloadAccess> make_payload_access() { return std::make_unique<StorePayloads>(); }
#else
std::unique_ptr<PayloadAccess> make_payload_access() { return nullptr; }
#endif

}  // namespace demlab::server::api
