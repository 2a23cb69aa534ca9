#include "run/assembly_cache.hpp"

#include "store/atomic_file.hpp"
#include "store/checkpoint_file.hpp"
#include "store/error.hpp"
#include "store/payload_reader.hpp"
#include "store/payload_writer.hpp"
#include "version/code_version.hpp"

namespace demlab::run::detail {

void store_in_cache(const std::filesystem::path& cache, const std::string& id,
                    const dem::Simulation& sim, const nlohmann::json& meta) {
    store::create_directories_durably(cache);
    const auto h5 = cache / (id + ".h5");
    store::RootInfo info{
        meta.dump(),    id,         static_cast<std::int64_t>(meta.value("seed", 0)),
        code_version(), "assembly", ""};
    auto w = store::PayloadWriter::create(h5, info);
    const std::size_t n = sim.size();
    std::vector<double> x(n), y(n), r(n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto id_i = static_cast<std::size_t>(sim.ids()[i]);
        const dem::Vec2 p = sim.position(i);
        x[id_i] = p.x;
        y[id_i] = p.y;
        r[id_i] = sim.radius(i);
    }
    w.write_array("/assembly/x", x, {n}, {"D50", "x1 of each disk centre, by particle id"});
    w.write_array("/assembly/y", y, {n}, {"D50", "x2 of each disk centre, by particle id"});
    w.write_array("/assembly/r", r, {n}, {"D50", "disk radius, by particle id"});
    const auto state = sim.save_state();
    w.write_blob("/assembly/dem_state", state, {"1", "complete DEM state (demlab checkpoint v1)"});
    w.finalize(0.0, meta.value("steps", std::int64_t{0}),
               {{"l1", sim.cell().l1()}, {"l2", sim.cell().l2()}});
    const std::string text = meta.dump(2);
    store::write_file_atomically(
        cache / (id + ".json"),
        std::span(reinterpret_cast<const std::byte*>(text.data()), text.size()));
}

std::optional<PreparedAssembly> load_from_cache(const std::filesystem::path& cache,
                                                const std::string& id, int threads) {
    const auto h5 = cache / (id + ".h5");
    if (cache.empty() || !std::filesystem::exists(h5)) return std::nullopt;
    try {
        auto reader = store::PayloadReader::open(h5);
        const auto blob = reader.read_blob("/assembly/dem_state");
        nlohmann::json meta = nlohmann::json::parse(reader.string_attribute("/", "spec"));
        return PreparedAssembly{dem::Simulation::restore_state(blob, threads), id, meta, true};
    } catch (const std::exception&) {
        return std::nullopt;  // unreadable or older recipe: make it again
    }
}

std::string preparation_key(const std::string& id) { return id + "@" + code_version(); }

std::vector<std::byte> stored_preparation(const std::filesystem::path& file, const std::string& key,
                                          std::uint32_t version) {
    try {
        auto f = store::load_checkpoint(file);
        if (f && f->version == version && f->spec_hash == key) return std::move(f->state);
    } catch (const store::Error&) {
        // torn, corrupt or unreadable: prepare from zero
    }
    return {};
}

PreparationSaver::PreparationSaver(std::filesystem::path file, std::string key,
                                   std::uint32_t version, GenerationCheckpointing policy,
                                   std::int64_t steps_at_start)
    : file_(std::move(file)),
      key_(std::move(key)),
      version_(version),
      policy_(policy),
      saved_steps_(steps_at_start) {}

void PreparationSaver::save_if_due(std::int64_t steps_run, bool stopping,
                                   const std::function<std::vector<std::byte>()>& state) {
    const double since_s = std::chrono::duration<double>(Clock::now() - saved_time_).count();
    const bool due = stopping ||
                     (policy_.every_steps > 0 && steps_run - saved_steps_ >= policy_.every_steps) ||
                     (policy_.every_s > 0 && since_s >= policy_.every_s);
    if (!due) return;
    store::CheckpointFile f;
    f.version = version_;
    f.spec_hash = key_;
    f.state = state();
    store::save_checkpoint(file_, f);
    saved_steps_ = steps_run;
    saved_time_ = Clock::now();
}

}  // namespace demlab::run::detail
