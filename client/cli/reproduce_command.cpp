#include "cli/reproduce_command.hpp"

#include <iostream>

#include "reproduce/reproduce.hpp"

namespace demlab::client {

ReproduceCommand& add_reproduce_command(CLI::App& app, ReproduceCommand& c) {
    c.app = app.add_subcommand("reproduce",
                               "run the paper's campaigns in this process and write the report");
    c.app->add_option("--scale", c.scale,
                      "tiny (CI), small (~15 min, 2 cores) or full (10,020 disks)");
    c.app->add_option("--out", c.out_dir,
                      "directory for payloads, cache and CSV (default reproduction-SCALE)");
    c.app->add_option("--threads", c.threads, "jobs run at once (each single-threaded)")
        ->check(CLI::Range(1, 256));
    c.app
        ->add_option("--packings", c.packings,
                     "packings (seeds 1..N) instead of the scale's own (full: 6); every "
                     "interval in the report is over packings")
        ->check(CLI::Range(1, 1000));
    c.app->add_option("--sizes", c.sizes,
                      "the packings' size law: paper_cell_height (the default; a 10,020-disk cell "
                      "134 D50 high, the paper's) or power_law (128.3 D50, the campaigns before "
                      "2026-12-25)");
    c.app->add_option("--relaxation", c.relaxation,
                      "how the packings are relaxed: local_damping (the default, the campaigns "
                      "in docs/) or fire (about 10x faster generation and the same e, z and "
                      "fabric, but about twice the small-strain B2: docs/physics.md)");
    c.app->add_option("--docs", c.docs,
                      "the Markdown report (default OUT/reproduction.md; figures go to its "
                      "figures/ folder)");
    c.app->add_option("--python", c.python, "Python with matplotlib for the figures");
    c.app->add_flag("--plan-only", c.plan_only, "print the plan and run nothing");
    c.app->add_flag("--reuse-payloads", c.reuse_payloads,
                    "read back jobs whose payload in --out is complete with the same spec "
                    "(an analysis change without rerunning; the report names the code version "
                    "that made them)");
    return c;
}

int run_reproduce(const ReproduceCommand& c, int argc, char** argv) {
    try {
        reproduce::ReproduceOptions o;
        o.scale = reproduce::parse_scale(c.scale);
        o.out_dir = c.out_dir.empty() ? "reproduction-" + c.scale : c.out_dir;
        o.docs_file =
            c.docs.empty() ? o.out_dir / "reproduction.md" : std::filesystem::path(c.docs);
        o.threads = c.threads;
        o.packings = c.packings;
        if (!c.sizes.empty()) o.sizes = c.sizes;
        if (!c.relaxation.empty()) o.relaxation = c.relaxation;
        o.python = c.python;
        o.plan_only = c.plan_only;
        o.reuse_payloads = c.reuse_payloads;
        for (int i = 0; i < argc; ++i) o.command += (i ? " " : "") + std::string(argv[i]);
        const auto r = reproduce::reproduce(o, std::cerr);
        return r.failed == 0 && (r.figures_ok || c.plan_only) ? 0 : 1;
    } catch (const std::invalid_argument& e) {
        std::cerr << "demlab reproduce: " << e.what() << "\n";
        return 3;
    } catch (const std::exception& e) {
        std::cerr << "demlab reproduce: " << e.what() << "\n";
        return 1;
    }
}

}  // namespace demlab::client
