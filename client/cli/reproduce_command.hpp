#pragma once
// `demlab reproduce --scale tiny|small|full`: the paper's campaigns in this process, then the
// report (src/reproduce/). Only the option parsing lives here.
#include <CLI/CLI.hpp>
#include <string>

namespace demlab::client {

struct ReproduceCommand {
    CLI::App* app = nullptr;
    std::string scale = "tiny";
    std::string out_dir;  ///< default: reproduction-<scale>
    std::string docs;     ///< default: <out>/reproduction.md (never the checkout's own docs/)
    std::string python = "/usr/bin/python3";
    int threads = 1;
    int packings = 0;        ///< 0: the scale's own
    std::string sizes;       ///< empty: the library's default (reproduce::ReproduceOptions::sizes)
    std::string relaxation;  ///< empty: the library's default (ReproduceOptions::relaxation)
    bool plan_only = false;
    bool reuse_payloads = false;
};

ReproduceCommand& add_reproduce_command(CLI::App& app, ReproduceCommand& c);
/// Exit codes: 0 done, 1 some job failed or figures failed, 3 bad option.
int run_reproduce(const ReproduceCommand& c, int argc, char** argv);

}  // namespace demlab::client
