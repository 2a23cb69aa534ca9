#include "run/run_start.hpp"

#include "protocol/loading.hpp"
#include "protocol/series.hpp"
#include "run/assembly_source.hpp"
#include "run/test_setup.hpp"
#include "store/error.hpp"

namespace demlab::run {

namespace {
// Whether a stored point of the uniform stage lies before this request's end of the stage: its
// schedule, restored into this request's, is still inside the stage (a run of this gamma_o would
// not have left the stage at or before that step).
bool precedes_stage_end(const store::CheckpointFile& point, const spec::ExperimentSpec& spec) {
    const UnpackedState state = unpack_state(point.state);
    if (state.parts.empty()) return false;
    // The rate and the cell height do not enter the test; the state restored sets the rest.
    protocol::Loading loading(loading_params(spec, 1.0), 1.0);
    loading.restore(state.parts[0]);
    return loading.stage() == 0 && !loading.done() &&
           !protocol::Loading::reaches_end(loading.lambda(), loading.lambda_end());
}

// The latest stored point of the uniform stage that this request has not passed, its partial
// copied to the payload's; empty when there is none.
std::optional<store::CheckpointFile> reuse_uniform_point(const spec::ExperimentSpec& spec,
                                                         const Options& options, RunStart& st) {
    const auto usable = [&](const store::CheckpointFile& f) { return precedes_stage_end(f, spec); };
    for (const auto& [step, point] :
         series_iv_uniform_points(options.assembly_cache, st.uniform_key))
        if (auto found = reuse_series_iv_prefix(point, options.payload, kStateVersion, usable)) {
            st.uniform_point_step = step;
            return found;
        }
    return std::nullopt;
}
}  // namespace

RunStart find_start(const nlohmann::json& canonical_spec, const spec::ExperimentSpec& spec,
                    const std::string& hash, const Options& options,
                    const std::filesystem::path& ckpt_path, int threads, Control& control,
                    const GenerationProgress& on_generation) {
    RunStart st;
    if (options.resume) {
        try {
            st.resume = store::load_checkpoint(ckpt_path);
            if (st.resume && (st.resume->spec_hash != hash || st.resume->version != kStateVersion))
                st.resume.reset();
        } catch (const store::Error&) {
            st.resume.reset();  // torn or corrupt: start again
        }
    }
    st.prefix = protocol::series_plan(spec.series).has_increment_stage()
                    ? series_iv_prefix_key(canonical_spec)
                    : "";
    st.stored_prefix = series_iv_prefix(options.assembly_cache, st.prefix);
    if (!st.resume && !st.prefix.empty() && !options.assembly_cache.empty()) {
        st.resume = reuse_series_iv_prefix(st.stored_prefix, options.payload, kStateVersion);
        st.prefix_reused = st.resume.has_value();
    }
    if (!st.prefix.empty() && spec.loading.gamma_o.value_or(0.0) > 0.0)
        st.uniform_key = series_iv_uniform_key(canonical_spec);
    if (!st.resume && !st.uniform_key.empty() && !options.assembly_cache.empty())
        st.resume = reuse_uniform_point(spec, options, st);
    if (st.resume) {
        try {
            st.writer.emplace(store::PayloadWriter::reopen(options.payload, st.resume->row_counts));
            st.state = unpack_state(st.resume->state);
            st.sim.emplace(dem::Simulation::restore_state(st.state.dem, threads));
        } catch (const std::exception& e) {
            control.on_notice(std::string("checkpoint not used, starting again: ") + e.what());
            // It described a partial that is now made again: it must not pair with the new one.
            std::error_code ec;
            std::filesystem::remove(ckpt_path, ec);
            st.writer.reset();
            st.sim.reset();
            st.resume.reset();
            st.prefix_reused = false;
            st.uniform_point_step = 0;
        }
    }
    if (st.resume) return st;
    PreparedAssembly prepared = prepare_assembly(
        spec, options.assembly_cache, threads, on_generation, options.max_particles,
        {options.generation_checkpoint_s, options.generation_checkpoint_steps > 0
                                              ? options.generation_checkpoint_steps
                                              : spec.numerics.checkpoint_interval});
    if (prepared.generation_steps_resumed > 0)
        control.on_notice("assembly generation resumed from its checkpoint at step " +
                          std::to_string(prepared.generation_steps_resumed) + " of " +
                          std::to_string(prepared.metadata.value("steps", std::int64_t{0})));
    st.assembly_id = prepared.id;
    st.assembly_meta = prepared.metadata;
    st.sim.emplace(std::move(prepared.sim));
    return st;
}

}  // namespace demlab::run
