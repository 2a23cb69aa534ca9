#include "interop/csv_export.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "interop/snapshot.hpp"
#include "interop/text_number.hpp"

namespace demlab::interop {
namespace {

struct Table {
    std::string header;  ///< "name [units]"
    bool integer = false;
    std::vector<double> values;
};

std::string header_of(const std::string& name, const std::string& units) {
    return units.empty() ? name : name + " [" + units + "]";
}

// Columns side by side; a shorter column (a partial payload) leaves its cells empty.
std::string columns_csv(const std::vector<Table>& cols) {
    std::ostringstream out;
    std::size_t rows = 0;
    for (std::size_t j = 0; j < cols.size(); ++j) {
        out << (j ? "," : "") << cols[j].header;
        rows = std::max(rows, cols[j].values.size());
    }
    out << "\n";
    for (std::size_t i = 0; i < rows; ++i) {
        for (std::size_t j = 0; j < cols.size(); ++j) {
            if (j) out << ",";
            if (i < cols[j].values.size())
                out << (cols[j].integer ? integer_text(cols[j].values[i])
                                        : number_text(cols[j].values[i]));
        }
        out << "\n";
    }
    return out.str();
}

// Datasets directly inside `group` ("/timeseries") with the given rank, in the payload's order
// but with `first` (those that exist) leading.
std::vector<const store::DatasetInfo*> datasets_in(const store::PayloadReader& reader,
                                                   const std::string& group, std::size_t rank,
                                                   const std::vector<std::string>& first) {
    std::vector<const store::DatasetInfo*> lead, rest;
    const std::string prefix = group + "/";
    for (const auto& d : reader.list()) {
        if (d.path.rfind(prefix, 0) != 0 || d.dims.size() != rank) continue;
        const std::string name = d.path.substr(prefix.size());
        if (name.find('/') != std::string::npos) continue;
        (std::find(first.begin(), first.end(), name) != first.end() ? lead : rest).push_back(&d);
    }
    std::sort(lead.begin(), lead.end(), [&](auto* a, auto* b) {
        auto pos = [&](const store::DatasetInfo* d) {
            return std::find(first.begin(), first.end(), d->path.substr(prefix.size())) -
                   first.begin();
        };
        return pos(a) < pos(b);
    });
    lead.insert(lead.end(), rest.begin(), rest.end());
    return lead;
}

Table table_of(const store::PayloadReader& reader, const store::DatasetInfo& d,
               const std::string& name) {
    Table t;
    t.header = header_of(name, d.units);
    t.integer = d.dtype.rfind("int", 0) == 0 || d.dtype.rfind("uint", 0) == 0;
    t.values = reader.read(d.path).data;
    return t;
}

std::string base_name(const std::string& path) { return path.substr(path.rfind('/') + 1); }

const std::vector<std::string> kIndexColumns{"step", "time", "gamma", "lambda", "stage"};

}  // namespace

std::vector<CsvFile> csv_files(const store::PayloadReader& reader, std::optional<int> snapshot) {
    std::vector<CsvFile> out;
    // Checked first, so a bad --snapshot fails before anything is written.
    std::vector<int> snaps;
    if (snapshot)
        snaps = select_snapshots(reader, snapshot);
    else
        snaps = snapshot_indices(reader);

    std::vector<Table> ts;
    for (const auto* d : datasets_in(reader, "/timeseries", 1, kIndexColumns))
        ts.push_back(table_of(reader, *d, base_name(d->path)));
    if (!ts.empty()) out.push_back({"timeseries.csv", columns_csv(ts)});

    std::vector<Table> index;  // the 1-D profile tables: what each profile row is
    for (const auto* d : datasets_in(reader, "/profiles", 1, kIndexColumns))
        index.push_back(table_of(reader, *d, base_name(d->path)));
    if (!index.empty()) out.push_back({"profiles.csv", columns_csv(index)});

    for (const auto* d : datasets_in(reader, "/profiles", 2, {})) {
        const auto a = reader.read(d->path);
        const std::size_t rows = a.dims[0], slices = a.dims[1];
        std::vector<Table> cols;
        Table row;
        row.header = "row";
        row.integer = true;
        for (std::size_t i = 0; i < rows; ++i) row.values.push_back(static_cast<double>(i));
        cols.push_back(std::move(row));
        for (const auto& t : index) {
            const std::string h = t.header.substr(0, t.header.find(' '));
            if (h == "step" || h == "gamma") cols.push_back(t);
        }
        for (std::size_t j = 0; j < slices; ++j) {
            Table c;
            c.header = header_of("slice_" + std::to_string(j), d->units);
            for (std::size_t i = 0; i < rows; ++i) c.values.push_back(a.data[i * slices + j]);
            cols.push_back(std::move(c));
        }
        out.push_back({"profile_" + base_name(d->path) + ".csv", columns_csv(cols)});
    }

    for (int k : snaps) {
        const Snapshot s = read_snapshot(reader, k, /*require_cell=*/false);
        std::vector<Table> cols;
        for (const auto& c : s.columns)
            cols.push_back({header_of(c.name, c.units), c.integer, c.values});
        char name[32];
        std::snprintf(name, sizeof name, "snapshot_%04d.csv", k);
        out.push_back({name, columns_csv(cols)});
    }
    return out;
}

}  // namespace demlab::interop
