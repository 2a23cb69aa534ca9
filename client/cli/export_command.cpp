#include "cli/export_command.hpp"

#include <filesystem>
#include <iostream>

#include "cli/fetch.hpp"
#include "cli/http_client.hpp"
#include "interop/export.hpp"

namespace demlab::client {
namespace {

// A SOURCE that names no file but looks like a path is a typo, not a job id.
bool looks_like_path(const std::string& s) {
    return s.find('/') != std::string::npos || s.ends_with(".h5") || s.ends_with(".partial");
}

}  // namespace

CLI::App* add_export_command(CLI::App& app, ExportOptions& opts) {
    auto* cmd = app.add_subcommand(
        "export", "export a payload (FILE.h5 or job id) for LAMMPS, OVITO, ParaView or CSV");
    cmd->add_option("source", opts.source, "payload FILE.h5, or a job id to fetch first")
        ->required();
    cmd->add_option("-f,--format", opts.format, "export format (docs/interop.md)")
        ->required()
        ->check(CLI::IsMember(interop::format_names()));
    cmd->add_option("-o,--output", opts.out,
                    "output file (a directory for csv and vtk); default: next to the payload");
    cmd->add_option("--snapshot", opts.snapshot, "export only snapshot K (/snapshots/KKKK)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_flag("--ascii", opts.ascii,
                  "vtk: write the arrays as ASCII text instead of base64 binary");
    cmd->footer(
        "Formats: docs/interop.md. lammps-dump, xyz and vtk (ParaView/VTK: a directory of .vtp "
        "files and particles.pvd) need snapshots in the payload.");
    return cmd;
}

int run_export(const ExportOptions& opts, const std::string& server, const std::string& token) {
    interop::ExportRequest req;
    req.out = opts.out;
    req.snapshot = opts.snapshot;
    req.ascii = opts.ascii;
    try {
        req.format = interop::parse_format(opts.format);
    } catch (const interop::ExportError& e) {
        std::cerr << "demlab: " << e.what() << "\n";
        return 3;
    }
    if (std::filesystem::is_regular_file(opts.source)) {
        req.payload = opts.source;
    } else if (looks_like_path(opts.source)) {
        std::cerr << "demlab: export: no payload file '" << opts.source
                  << "' (SOURCE is a payload .h5 file or a job id)\n";
        return 3;
    } else {
        const auto dir = opts.out.empty() ? std::filesystem::path(".")
                                          : std::filesystem::path(opts.out).parent_path();
        req.payload = (dir.empty() ? std::filesystem::path(".") : dir) / (opts.source + ".h5");
        HttpClient c(server, token);
        if (int rc = fetch_payload(c, opts.source, req.payload.string()); rc != 0) return rc;
    }
    try {
        for (const auto& f : interop::export_payload(req))
            std::cerr << "demlab: wrote " << f.string() << "\n";
    } catch (const interop::ExportError& e) {
        std::cerr << "demlab: export: " << e.what() << "\n";
        return 3;
    }
    return 0;
}

}  // namespace demlab::client
