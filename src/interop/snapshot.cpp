#include "interop/snapshot.hpp"

#include <algorithm>
#include <cstdio>

#include "interop/export_error.hpp"

namespace demlab::interop {
namespace {

constexpr const char* kPrefix = "/snapshots/";

// "/snapshots/0012/x" -> 12; -1 for anything else (contacts, other groups).
int index_of(const std::string& path, std::string* name) {
    const std::string prefix(kPrefix);
    if (path.rfind(prefix, 0) != 0 || path.size() < prefix.size() + 6) return -1;
    const std::string digits = path.substr(prefix.size(), 4);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
        return -1;
    if (path[prefix.size() + 4] != '/') return -1;
    const std::string rest = path.substr(prefix.size() + 5);
    if (rest.find('/') != std::string::npos) return -1;  // /snapshots/NNNN/contacts/...
    if (name != nullptr) *name = rest;
    return std::stoi(digits);
}

std::string list_text(const std::vector<int>& v) {
    std::string s;
    for (int i : v) {
        if (!s.empty()) s += ", ";
        s += std::to_string(i);
    }
    return s;
}

double number_attribute(const nlohmann::json& attrs, const std::string& group, const char* key) {
    if (!attrs.contains(key) || !attrs[key].is_number()) {
        throw ExportError(
            "snapshot " + group + " has no numeric attribute '" + key +
            "' (the cell l1, l2, offset): the payload predates snapshot cell attributes; "
            "re-run the experiment with this demlab to export its snapshots");
    }
    return attrs[key].get<double>();
}

// The series a payload names: its root attribute, else the spec's (older or hand-made payloads).
std::string series_of(const store::PayloadReader& reader) {
    const auto root = reader.root_attributes();
    if (root.contains("series") && root["series"].is_string())
        return root["series"].get<std::string>();
    if (!root.contains("spec") || !root["spec"].is_string()) return "";
    const auto spec = nlohmann::json::parse(root["spec"].get<std::string>(), nullptr, false);
    if (spec.is_object() && spec.contains("series") && spec["series"].is_string())
        return spec["series"].get<std::string>();
    return "";
}

}  // namespace

const char* time_measure_name(TimeMeasure measure) {
    return measure == TimeMeasure::lambda ? "lambda" : "gamma";
}

TimeMeasure time_measure(const store::PayloadReader& reader) {
    return series_of(reader) == "III" ? TimeMeasure::lambda : TimeMeasure::gamma;
}

const Column& Snapshot::column(const std::string& name) const {
    for (const auto& c : columns)
        if (c.name == name) return c;
    throw ExportError("snapshot " + group + " has no dataset '" + name + "'");
}

std::string snapshot_group(int index) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "/snapshots/%04d", index);
    return buf;
}

std::vector<int> snapshot_indices(const store::PayloadReader& reader) {
    std::vector<int> out;
    for (const auto& d : reader.list()) {
        std::string name;
        const int k = index_of(d.path, &name);
        if (k >= 0 && name == "x") out.push_back(k);
    }
    std::sort(out.begin(), out.end());
    return out;
}

std::vector<int> select_snapshots(const store::PayloadReader& reader,
                                  std::optional<int> requested) {
    const auto all = snapshot_indices(reader);
    if (all.empty()) {
        throw ExportError("payload " + reader.path().string() +
                          " has no snapshots (/snapshots/NNNN): this format needs particle "
                          "snapshots; request them with outputs.snapshots in the spec, or use "
                          "--format csv");
    }
    if (!requested) return all;
    if (std::find(all.begin(), all.end(), *requested) == all.end()) {
        throw ExportError("--snapshot " + std::to_string(*requested) +
                          " is out of range: payload " + reader.path().string() +
                          " has snapshots " + list_text(all));
    }
    return {*requested};
}

Snapshot read_snapshot(const store::PayloadReader& reader, int index, bool require_cell) {
    Snapshot s;
    s.index = index;
    s.group = snapshot_group(index);
    const auto attrs = reader.attributes(s.group);
    s.step = static_cast<std::int64_t>(number_attribute(attrs, s.group, "step"));
    s.gamma = number_attribute(attrs, s.group, "gamma");
    s.lambda = number_attribute(attrs, s.group, "lambda");
    s.measure = time_measure(reader);
    if (require_cell) {
        s.cell.l1 = number_attribute(attrs, s.group, "l1");
        s.cell.l2 = number_attribute(attrs, s.group, "l2");
        s.cell.offset = number_attribute(attrs, s.group, "offset");
        s.cell.shear = number_attribute(attrs, s.group, "shear");
    }

    // The fixed leading columns, then the rest in the payload's (sorted) order.
    const std::vector<std::string> lead{"id", "x", "y", "r"};
    std::vector<std::string> names = lead;
    for (const auto& d : reader.list()) {
        std::string name;
        if (index_of(d.path, &name) != index || d.dims.size() != 1) continue;
        if (std::find(lead.begin(), lead.end(), name) == lead.end()) names.push_back(name);
    }
    for (const auto& name : names) {
        const std::string path = s.group + "/" + name;
        if (!reader.has_dataset(path))
            throw ExportError("snapshot " + s.group + " has no dataset '" + name + "'");
        const auto& info = reader.info(path);
        Column c;
        c.name = name;
        c.units = info.units;
        c.dtype = info.dtype;
        c.integer = info.dtype.rfind("int", 0) == 0 || info.dtype.rfind("uint", 0) == 0;
        c.values = reader.read(path).data;
        if (!s.columns.empty() && c.values.size() != s.size()) continue;  // not per particle
        s.columns.push_back(std::move(c));
    }
    return s;
}

}  // namespace demlab::interop
