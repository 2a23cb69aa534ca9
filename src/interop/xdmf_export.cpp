#include "interop/xdmf_export.hpp"

#include <sstream>

#include "interop/export_error.hpp"
#include "interop/snapshot.hpp"
#include "interop/text_number.hpp"

namespace demlab::interop {
namespace {

std::string xml_escape(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

// XDMF's NumberType and Precision of a payload dtype.
std::string number_type(const std::string& dtype) {
    if (dtype == "float64") return "NumberType=\"Float\" Precision=\"8\"";
    if (dtype == "float32") return "NumberType=\"Float\" Precision=\"4\"";
    if (dtype == "int32") return "NumberType=\"Int\" Precision=\"4\"";
    if (dtype == "int64") return "NumberType=\"Int\" Precision=\"8\"";
    if (dtype == "uint8") return "NumberType=\"UChar\" Precision=\"1\"";
    throw ExportError("dataset type " + dtype + " has no XDMF number type");
}

std::string dims_text(const std::vector<hsize_t>& dims) {
    std::string s;
    for (auto d : dims) {
        if (!s.empty()) s += ' ';
        s += std::to_string(d);
    }
    return s;
}

class Writer {
  public:
    Writer(const store::PayloadReader& reader, std::string h5)
        : reader_(reader), h5_(xml_escape(h5)) {}

    void hdf_item(const std::string& path, const std::string& indent) {
        const auto& info = reader_.info(path);
        out_ << indent << "<DataItem Format=\"HDF\" Dimensions=\"" << dims_text(info.dims) << "\" "
             << number_type(info.dtype) << ">" << h5_ << ":" << path << "</DataItem>\n";
    }

    void attribute(const std::string& name, const std::string& path, const std::string& indent) {
        const auto& info = reader_.info(path);
        out_ << indent << "<Attribute Name=\"" << name
             << "\" AttributeType=\"Scalar\" Center=\"Node\">\n";
        out_ << indent << "  <Information Name=\"units\" Value=\"" << xml_escape(info.units)
             << "\"/>\n";
        hdf_item(path, indent + "  ");
        out_ << indent << "</Attribute>\n";
    }

    void profiles() {
        std::vector<const store::DatasetInfo*> grid;
        for (const auto& d : reader_.list())
            if (d.path.rfind("/profiles/", 0) == 0 && d.dims.size() == 2 && d.dims[0] > 0)
                grid.push_back(&d);
        if (grid.empty()) return;
        wrote_any_ = true;
        // Partial payloads may hold tables a row apart: the grid takes the shortest.
        auto dims = grid.front()->dims;
        for (const auto* d : grid) dims[0] = std::min(dims[0], d->dims[0]);
        out_ << "    <!-- output row (y, slowest) x slice (x, bottom to top); rows line up with "
                "the 1-D /profiles tables (step, gamma, lambda) -->\n";
        out_ << "    <Grid Name=\"profiles\" GridType=\"Uniform\">\n";
        out_ << "      <Topology TopologyType=\"2DCoRectMesh\" Dimensions=\"" << dims_text(dims)
             << "\"/>\n";
        out_ << "      <Geometry GeometryType=\"ORIGIN_DXDY\">\n"
             << "        <DataItem Format=\"XML\" Dimensions=\"2\" NumberType=\"Float\" "
                "Precision=\"8\">0 0</DataItem>\n"
             << "        <DataItem Format=\"XML\" Dimensions=\"2\" NumberType=\"Float\" "
                "Precision=\"8\">1 1</DataItem>\n"
             << "      </Geometry>\n";
        for (const auto* d : grid) {
            if (d->dims != dims) continue;  // a row behind: would not fit the grid
            attribute(d->path.substr(d->path.rfind('/') + 1), d->path, "      ");
        }
        out_ << "    </Grid>\n";
    }

    void snapshot(int index) {
        // Only the metadata is needed here, but read_snapshot also checks id/x/y/r exist.
        const Snapshot s = read_snapshot(reader_, index, /*require_cell=*/false);
        const std::size_t n = s.size();
        const std::string g = s.group;
        out_ << "      <Grid Name=\"snapshot_" << g.substr(g.rfind('/') + 1)
             << "\" GridType=\"Uniform\">\n";
        // Time is the driving measure: a Series III run's gamma is 0 in every snapshot.
        out_ << "        <Time Value=\"" << number_text(s.time()) << "\"/>\n";
        out_ << "        <Information Name=\"time_measure\" Value=\""
             << time_measure_name(s.measure) << "\"/>\n";
        out_ << "        <Information Name=\"step\" Value=\"" << s.step << "\"/>\n";
        out_ << "        <Information Name=\"gamma\" Value=\"" << number_text(s.gamma) << "\"/>\n";
        out_ << "        <Information Name=\"lambda\" Value=\"" << number_text(s.lambda)
             << "\"/>\n";
        out_ << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
             << "\" NodesPerElement=\"1\">\n";
        // Rows are ordered by particle id (id[k] = k), so /id is the point list 0..n-1 itself.
        const auto& ids = s.column("id").values;
        bool identity = true;
        for (std::size_t k = 0; k < n && identity; ++k) identity = ids[k] == static_cast<double>(k);
        if (identity) {
            hdf_item(g + "/id", "          ");
        } else {
            out_ << "          <DataItem Format=\"XML\" Dimensions=\"" << n
                 << "\" NumberType=\"Int\" Precision=\"4\">";
            for (std::size_t k = 0; k < n; ++k) out_ << (k ? " " : "") << k;
            out_ << "</DataItem>\n";
        }
        out_ << "        </Topology>\n";
        // X_Y_Z needs a z array; the payload has none (2-D), so it is given inline as zeros.
        out_ << "        <Geometry GeometryType=\"X_Y_Z\">\n";
        hdf_item(g + "/x", "          ");
        hdf_item(g + "/y", "          ");
        out_ << "          <DataItem Format=\"XML\" Dimensions=\"" << n
             << "\" NumberType=\"Float\" Precision=\"8\">";
        for (std::size_t k = 0; k < n; ++k) out_ << (k ? " 0" : "0");
        out_ << "</DataItem>\n";
        out_ << "        </Geometry>\n";
        for (const auto& c : s.columns)
            if (c.name != "x" && c.name != "y") attribute(c.name, g + "/" + c.name, "        ");
        out_ << "      </Grid>\n";
    }

    std::string document(const std::vector<int>& snapshots) {
        out_ << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
             << "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">\n"
             << "  <Domain>\n";
        profiles();
        if (!snapshots.empty()) {
            wrote_any_ = true;
            out_ << "    <Grid Name=\"snapshots\" GridType=\"Collection\" "
                    "CollectionType=\"Temporal\">\n";
            for (int k : snapshots) snapshot(k);
            out_ << "    </Grid>\n";
        }
        if (!wrote_any_) {
            throw ExportError("payload " + reader_.path().string() +
                              " has neither 2-D profiles nor snapshots: nothing for an XDMF "
                              "sidecar to show; use --format csv for its time series");
        }
        out_ << "  </Domain>\n</Xdmf>\n";
        return out_.str();
    }

  private:
    const store::PayloadReader& reader_;
    std::string h5_;
    std::ostringstream out_;
    bool wrote_any_ = false;
};

}  // namespace

std::string xdmf_document(const store::PayloadReader& reader, const std::string& h5_reference,
                          const std::vector<int>& snapshots) {
    return Writer(reader, h5_reference).document(snapshots);
}

}  // namespace demlab::interop
