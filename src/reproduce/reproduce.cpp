#include "reproduce/reproduce.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>

#include "reproduce/csv_tables.hpp"
#include "reproduce/figures.hpp"
#include "reproduce/plan.hpp"
#include "reproduce/pool.hpp"
#include "reproduce/report.hpp"

namespace demlab::reproduce {

namespace {
// Creates the directory and proves it writable, or names the option that pointed at it.
void require_writable_dir(const std::filesystem::path& dir, const char* option) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    const auto probe = dir / ".demlab-write-probe";
    std::ofstream out(probe);
    if (ec || !out)
        throw std::invalid_argument(std::string(option) + ": cannot write to '" + dir.string() +
                                    "'" + (ec ? " (" + ec.message() + ")" : ""));
    out.close();
    std::filesystem::remove(probe, ec);
}

// Adds one job's time to its series' row (rows in the order the series first appear).
void add_series_time(std::vector<SeriesTime>& rows, const std::string& series,
                     const JobOutcome& r) {
    auto it = std::find_if(rows.begin(), rows.end(),
                           [&](const SeriesTime& st) { return st.series == series; });
    if (it == rows.end()) it = rows.insert(rows.end(), SeriesTime{series});
    ++it->jobs;
    if (r.reused) ++it->read_back;
    if (r.ok) it->job_seconds += r.wall_time_s;
}

void print_plan(const Plan& plan, std::ostream& log) {
    log << "demlab reproduce: scale " << to_string(plan.settings.scale) << ", " << plan.jobs.size()
        << " jobs (" << plan.count("assembly") << " assemblies, " << plan.count("I")
        << " Series I, " << plan.count("II") << " Series II, " << plan.count("III")
        << " Series III, " << plan.count("IV") << " Series IV, " << plan.count("moduli")
        << " small-strain moduli), " << plan.settings.particles << " disks each\n";
}
}  // namespace

ReproduceResult reproduce(const ReproduceOptions& options, std::ostream& log) {
    if (options.threads < 1) throw std::invalid_argument("--threads: must be at least 1");
    ScaleSettings settings = settings_for(options.scale);
    if (options.packings != 0) settings = with_packings(settings, options.packings);
    settings = with_sizes(settings, options.sizes);
    settings = with_relaxation(settings, options.relaxation);
    const Plan plan = make_plan(settings);
    print_plan(plan, log);
    ReproduceResult result;
    result.jobs = plan.jobs.size();
    if (options.plan_only) {
        // Cost in particle-strain at the campaign's rate (Plan::Job::strain_work).
        double work = 0.0;
        for (const auto& j : plan.jobs) work += j.strain_work;
        log << "demlab reproduce: " << work
            << " particle-strain units planned at the campaign's rate (each Series IV uniform "
               "stage run once per packing); docs/reproduction-full.md records the full scale's "
               "wall time\n";
        return result;
    }
    require_writable_dir(options.out_dir, "--out");
    const auto docs_dir = options.docs_file.parent_path().empty() ? std::filesystem::path(".")
                                                                  : options.docs_file.parent_path();
    require_writable_dir(docs_dir, "--docs");
    const auto figure_dir = docs_dir / "figures";
    require_writable_dir(figure_dir, "--docs (its figures/ folder)");

    const auto t0 = std::chrono::steady_clock::now();
    PoolOptions po;
    po.payload_dir = options.out_dir / "payloads";
    po.assembly_cache = options.out_dir / "assembly-cache";
    po.workers = options.threads;
    po.reuse_payloads = options.reuse_payloads;
    std::filesystem::create_directories(po.payload_dir);
    po.on_done = [&](std::size_t, const Job& job, const JobOutcome& r, std::size_t done) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.1f s", r.wall_time_s);
        log << "[" << done << "/" << plan.jobs.size() << "] " << job.name << ": "
            << (r.ok ? std::string(buf) + (r.reused ? " (read back)" : "") : "FAILED " + r.error)
            << "\n"
            << std::flush;
    };
    const auto outcomes = run_jobs(plan, po);
    const auto jobs_done = std::chrono::steady_clock::now();

    RunInfo info;
    info.command = options.command;
    info.workers = options.threads;
    for (std::size_t i = 0; i < outcomes.size(); ++i) {
        const auto& r = outcomes[i];
        add_series_time(info.series_times, plan.jobs[i].series_name, r);
        if (!r.ok) {
            ++info.jobs_failed;
            continue;
        }
        // The steps it ran: a Series IV branch's count includes the stage it resumed from (with
        // it, the full scale's throughput read 9.2e7 particle-steps/s per worker).
        info.particle_steps +=
            static_cast<double>(plan.settings.particles) * static_cast<double>(r.steps_run);
        info.job_seconds += r.wall_time_s;
        const auto& j = plan.jobs[i];
        if (j.series_name == "II" && r.steps > 0)
            info.steps_per_strain = static_cast<double>(r.steps) / plan.settings.gamma_max_ii;
    }
    const Measurements m = measure(plan, outcomes);
    result.claims = compare_with_paper(m, plan.settings);
    const auto csv_dir = options.out_dir / "csv";
    write_csv_tables(m, csv_dir);
    const std::string prefix = "reproduction-" + std::string(to_string(plan.settings.scale));
    const FigureResult figs = make_figures(csv_dir, figure_dir, prefix, options.python);
    result.figures_ok = figs.ok;
    info.figures_error = figs.error;
    for (const auto& f : figs.files)
        info.figures.push_back(std::filesystem::path("figures") / f.filename());
    const auto now = std::chrono::steady_clock::now();
    info.wall_time_s = std::chrono::duration<double>(now - t0).count();
    info.jobs_wall_s = std::chrono::duration<double>(jobs_done - t0).count();
    info.analysis_wall_s = std::chrono::duration<double>(now - jobs_done).count();
    write_report(options.docs_file, plan, m, result.claims, info);
    result.failed = info.jobs_failed;
    result.wall_time_s = info.wall_time_s;
    for (const auto& st : info.series_times) {
        log << "demlab reproduce: " << st.series << ": " << st.jobs << " jobs (" << st.read_back
            << " read back), " << st.job_seconds << " job-seconds\n";
    }
    log << "demlab reproduce: jobs " << info.jobs_wall_s << " s wall on " << info.workers
        << " workers, analysis " << info.analysis_wall_s << " s\n";
    log << "demlab reproduce: wrote " << options.docs_file.string() << " (" << info.wall_time_s
        << " s, " << info.jobs_failed << " failed jobs" << (figs.ok ? "" : ", figures FAILED")
        << ")\n";
    return result;
}

}  // namespace demlab::reproduce
