#include "spec/experiment_spec.hpp"

#include "spec/canonical.hpp"
#include "spec/codes.hpp"
#include "spec/validate.hpp"

namespace demlab::spec {
namespace {

using json = nlohmann::json;

template <typename T>
std::optional<T> optional_member(const json& object, const char* key) {
    const auto it = object.find(key);
    if (it == object.end()) return std::nullopt;
    return it->get<T>();
}

Series series_from(const std::string& s) {
    if (const std::optional<Series> named = series_named(s)) return *named;
    throw SpecError(
        {make_problem(codes::value_not_allowed, "/series", "/series: \"" + s + "\" is not a series",
                      s, "one of \"I\", \"II\", \"III\", \"IV\"")});
}

Assembly assembly_from(const json& a) {
    Assembly out;
    if (a.contains("generate")) {
        const json& g = a.at("generate");
        out.kind = AssemblyKind::generate;
        out.generate.particles = g.at("particles").get<std::int64_t>();
        out.generate.d_min = g.at("d_min").get<double>();
        out.generate.d_max = g.at("d_max").get<double>();
        out.generate.aspect = g.at("aspect").get<double>();
        out.generate.target_void_ratio = g.at("target_void_ratio").get<double>();
        out.generate.compaction_friction = g.at("compaction_friction").get<double>();
        out.generate.max_unbalanced = g.at("max_unbalanced").get<double>();
        out.generate.fire_relaxation = g.at("relaxation").get<std::string>() == "fire";
        out.generate.paper_cell_height_sizes =
            g.at("sizes").get<std::string>() == "paper_cell_height";
    } else if (a.contains("stored")) {
        out.kind = AssemblyKind::stored;
        out.stored_id = a.at("stored").at("id").get<std::string>();
    } else {
        const json& i = a.at("import");
        out.kind = AssemblyKind::imported;
        out.import_format = i.at("format").get<std::string>() == "xyr" ? ImportFormat::xyr
                                                                       : ImportFormat::lammps_data;
        out.import_content = i.at("content").get<std::string>();
    }
    return out;
}

Loading loading_from(const json& l) {
    Loading out;
    out.sigma22 = l.at("sigma22").get<double>();
    if (l.contains("rate")) {
        out.inertial_number = optional_member<double>(l.at("rate"), "inertial_number");
        out.strain_rate = optional_member<double>(l.at("rate"), "strain_rate");
    }
    out.gamma_max = optional_member<double>(l, "gamma_max");
    out.n = optional_member<int>(l, "n");
    out.phi = optional_member<double>(l, "phi");
    out.gamma_o = optional_member<double>(l, "gamma_o");
    out.condition = optional_member<int>(l, "condition");
    if (l.contains("increment")) {
        const json& i = l.at("increment");
        Increment inc;
        inc.sign = optional_member<int>(i, "sign");
        inc.size = i.at("size").get<double>();
        inc.gradient_ratio = optional_member<double>(i, "gradient_ratio");
        inc.hold = i.value("hold", false);
        inc.uniform_control = i.value("uniform_control", false);
        out.increment = inc;
    }
    return out;
}

ExperimentSpec parse_unchecked(const json& c) {
    ExperimentSpec s;
    s.schema_version = c.at("schema_version").get<int>();
    s.series = series_from(c.at("series").get<std::string>());
    s.seed = c.at("seed").get<std::uint64_t>();
    s.label = optional_member<std::string>(c, "label");
    s.assembly = assembly_from(c.at("assembly"));

    const json& m = c.at("material");
    s.material.friction = m.at("friction").get<double>();
    s.material.kt_over_kn = m.at("kt_over_kn").get<double>();
    s.material.kn_over_p0 = optional_member<double>(m.at("stiffness"), "kn_over_p0");
    s.material.indentation = optional_member<double>(m.at("stiffness"), "indentation");

    s.loading = loading_from(c.at("loading"));

    const json& o = c.at("outputs");
    s.outputs.profile_interval = o.at("profile_interval").get<double>();
    s.outputs.timeseries_interval = o.at("timeseries_interval").get<double>();
    s.outputs.slices = o.at("slices").get<int>();
    s.outputs.snapshots = o.at("snapshots").get<std::vector<double>>();
    s.outputs.contact_forces = o.at("contact_forces").get<bool>();
    s.outputs.body_forces = o.at("body_forces").get<bool>();
    s.outputs.void_cells = o.at("void_cells").get<bool>();
    s.outputs.void_cell_increment = o.at("void_cell_increment").get<double>();

    const json& n = c.at("numerics");
    s.numerics.time_step_fraction = optional_member<double>(n, "time_step_fraction");
    s.numerics.local_damping = optional_member<double>(n, "local_damping");
    s.numerics.viscous_damping = n.at("viscous_damping").get<double>();
    s.numerics.servo_gain = n.at("servo_gain").get<double>();
    s.numerics.skin = n.at("skin").get<double>();
    s.numerics.threads = n.at("threads").get<int>();
    s.numerics.checkpoint_interval = n.at("checkpoint_interval").get<std::int64_t>();
    const json& b = n.at("body_force");
    s.numerics.body_force.law =
        b.at("law").get<std::string>() == "pid" ? BodyForceLaw::pid : BodyForceLaw::projection;
    s.numerics.body_force.node_spacing = b.at("node_spacing").get<double>();
    s.numerics.body_force.tracking_strain = b.at("tracking_strain").get<double>();
    s.numerics.body_force.tracking_time = b.at("tracking_time").get<double>();
    s.numerics.body_force.omega_c = b.at("omega_c").get<double>();
    s.numerics.body_force.zeta = b.at("zeta").get<double>();
    s.numerics.body_force.integral = b.at("integral").get<double>();
    s.numerics.body_force.update_interval = b.at("update_interval").get<int>();

    if (c.contains("accuracy"))
        s.accuracy = Accuracy{c.at("accuracy").at("sigma21_abs").get<double>()};
    return s;
}

}  // namespace

ExperimentSpec parse_experiment(const json& canonical) {
    try {
        return parse_unchecked(canonical);
    } catch (const json::exception& e) {
        throw SpecError({make_problem(codes::schema_violation, "",
                                      std::string("spec is not in canonical form: ") + e.what(),
                                      nullptr, "the output of canonicalize_experiment")});
    }
}

ParseResult load_experiment(const json& request) {
    ParseResult result;
    result.problems = validate_experiment(request);
    if (!result.problems.empty()) return result;
    json canonical = detail::canonical_from_valid(request);
    try {
        result.spec = parse_experiment(canonical);
    } catch (const SpecError& e) {
        result.problems = e.problems();
        return result;
    }
    result.hash = spec_hash(canonical);
    result.canonical = std::move(canonical);
    return result;
}

}  // namespace demlab::spec
