#include "interop/export.hpp"

#include <sstream>

#include "interop/csv_export.hpp"
#include "interop/extxyz_export.hpp"
#include "interop/lammps_dump_export.hpp"
#include "interop/snapshot.hpp"
#include "interop/vtk_export.hpp"
#include "interop/xdmf_export.hpp"
#include "store/atomic_file.hpp"
#include "store/payload_reader.hpp"

namespace demlab::interop {
namespace {

void write_text(const std::filesystem::path& path, const std::string& text) {
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
    const auto* bytes = reinterpret_cast<const std::byte*>(text.data());
    store::write_file_atomically(path, std::span<const std::byte>(bytes, text.size()));
}

std::vector<Snapshot> read_snapshots(const store::PayloadReader& reader,
                                     std::optional<int> requested) {
    std::vector<Snapshot> out;
    for (int k : select_snapshots(reader, requested)) out.push_back(read_snapshot(reader, k));
    return out;
}

// How the sidecar names the payload: relative to the sidecar's directory, so the pair can be
// moved together.
std::string h5_reference(const std::filesystem::path& payload, const std::filesystem::path& xdmf) {
    const auto dir = std::filesystem::absolute(xdmf).parent_path();
    const auto rel = std::filesystem::absolute(payload).lexically_relative(dir);
    return (rel.empty() ? std::filesystem::absolute(payload) : rel).generic_string();
}

}  // namespace

const std::vector<std::string>& format_names() {
    static const std::vector<std::string> names{"lammps-dump", "xyz", "xdmf", "csv", "vtk"};
    return names;
}

Format parse_format(std::string_view name) {
    const auto& names = format_names();
    for (std::size_t i = 0; i < names.size(); ++i)
        if (names[i] == name) return static_cast<Format>(i);
    std::string allowed;
    for (const auto& n : names) {
        if (!allowed.empty()) allowed += ", ";
        allowed += n;
    }
    throw ExportError("--format '" + std::string(name) + "' is not known; allowed: " + allowed);
}

std::filesystem::path default_output(const std::filesystem::path& payload, Format format) {
    auto base = payload;
    switch (format) {
        case Format::lammps_dump:
            return base.replace_extension(".dump");
        case Format::xyz:
            return base.replace_extension(".xyz");
        case Format::xdmf:
            return base.replace_extension(".xdmf");
        case Format::csv:
            return payload.parent_path() / (payload.stem().string() + "_csv");
        case Format::vtk:
            break;
    }
    return payload.parent_path() / (payload.stem().string() + "_vtk");
}

std::vector<std::filesystem::path> export_payload(const ExportRequest& request) {
    if (request.snapshot && *request.snapshot < 0)
        throw ExportError("--snapshot must be >= 0 (got " + std::to_string(*request.snapshot) +
                          ")");
    if (request.ascii && request.format != Format::vtk)
        throw ExportError("--ascii applies to --format vtk only (the other formats are text)");
    const auto reader = store::PayloadReader::open(request.payload);
    const auto out =
        request.out.empty() ? default_output(request.payload, request.format) : request.out;
    switch (request.format) {
        case Format::lammps_dump: {
            std::ostringstream text;
            write_lammps_dump(text, read_snapshots(reader, request.snapshot));
            write_text(out, text.str());
            return {out};
        }
        case Format::xyz: {
            std::ostringstream text;
            write_extxyz(text, read_snapshots(reader, request.snapshot));
            write_text(out, text.str());
            return {out};
        }
        case Format::xdmf: {
            // Snapshots are optional here (the profiles alone are worth a sidecar), unless one
            // was asked for.
            std::vector<int> snaps = request.snapshot ? select_snapshots(reader, request.snapshot)
                                                      : snapshot_indices(reader);
            write_text(out, xdmf_document(reader, h5_reference(request.payload, out), snaps));
            return {out};
        }
        case Format::csv: {
            const auto files = csv_files(reader, request.snapshot);
            std::vector<std::filesystem::path> written;
            for (const auto& f : files) {
                write_text(out / f.name, f.text);
                written.push_back(out / f.name);
            }
            return written;
        }
        case Format::vtk: {
            // All files are made (and every snapshot checked) before the first is written.
            std::vector<std::filesystem::path> written;
            const auto encoding = request.ascii ? VtkEncoding::ascii : VtkEncoding::binary;
            for (const auto& f : vtk_files(reader, request.snapshot, encoding)) {
                write_text(out / f.name, f.text);
                written.push_back(out / f.name);
            }
            return written;
        }
    }
    throw ExportError("unreachable: unknown format");
}

}  // namespace demlab::interop
