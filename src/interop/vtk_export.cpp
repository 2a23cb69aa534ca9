#include "interop/vtk_export.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <sstream>
#include <utility>

#include "interop/export_error.hpp"
#include "interop/text_number.hpp"

namespace demlab::interop {
namespace {

// Values per line in the ASCII arrays, as VTK's own writer does: files stay readable.
constexpr std::size_t kPerLine = 6;

std::string header(VtkEncoding encoding) {
    std::string h =
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" "
        "byte_order=\"LittleEndian\"";
    // Binary arrays start with their byte count, in this type.
    if (encoding == VtkEncoding::binary) h += " header_type=\"UInt64\"";
    return h + ">\n  <PolyData>\n";
}

// VTK's type name of a payload dtype: float64 -> Float64, int32 -> Int32, uint8 -> UInt8.
std::string vtk_type(const std::string& dtype) {
    std::string out;
    if (dtype.rfind("float", 0) == 0) {
        out = "Float";
        out += dtype.substr(5);
    } else if (dtype.rfind("uint", 0) == 0) {
        out = "UInt";
        out += dtype.substr(4);
    } else if (dtype.rfind("int", 0) == 0) {
        out = "Int";
        out += dtype.substr(3);
    } else {
        throw ExportError("dataset type " + dtype + " has no VTK type");
    }
    return out;
}

bool is_integer_type(const std::string& vtk) { return vtk.find("Int") != std::string::npos; }

void append_little_endian(std::string& bytes, std::uint64_t bits, int width) {
    for (int b = 0; b < width; ++b) bytes += static_cast<char>((bits >> (8 * b)) & 0xff);
}

// How the values of a VTK type become little-endian bytes (payload integers are exact in the
// double), resolved once per array.
struct BinaryType {
    enum Kind { float64, float32, integer } kind;
    int width;  ///< bytes per value
    bool is_unsigned;

    explicit BinaryType(const std::string& type)
        : kind(type == "Float64"   ? float64
               : type == "Float32" ? float32
                                   : integer),
          width(kind == float64   ? 8
                : kind == float32 ? 4
                                  : std::stoi(type.substr(type.find("Int") + 3)) / 8),
          is_unsigned(type[0] == 'U') {}

    void append(std::string& bytes, double v) const {
        switch (kind) {
            case float64:
                return append_little_endian(bytes, std::bit_cast<std::uint64_t>(v), 8);
            case float32:
                return append_little_endian(bytes,
                                            std::bit_cast<std::uint32_t>(static_cast<float>(v)), 4);
            case integer:
                break;
        }
        const auto bits = is_unsigned ? static_cast<std::uint64_t>(v)
                                      : static_cast<std::uint64_t>(static_cast<std::int64_t>(v));
        append_little_endian(bytes, bits, width);
    }
};

std::string base64(const std::string& bytes) {
    static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
        std::uint32_t word = 0;
        for (std::size_t k = 0; k < 3; ++k)
            word = (word << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
        for (std::size_t k = 0; k < 4; ++k)
            out += k <= n ? digits[(word >> (18 - 6 * k)) & 0x3f] : '=';
    }
    return out;
}

// A DataArray of `type` holding value(0..count-1); names are payload object names
// ([A-Za-z0-9_.-]) or fixed, so they need no XML escaping. ASCII: integers and shortest
// round-trip decimals, kPerLine per line. Binary (VTK's inline "binary" format): base64 of the
// UInt64 byte count followed by the little-endian values.
void data_array(std::ostream& out, const std::string& type, const std::string& name,
                std::size_t components, std::size_t count,
                const std::function<double(std::size_t)>& value, VtkEncoding encoding) {
    const bool binary = encoding == VtkEncoding::binary;
    out << "        <DataArray type=\"" << type << "\"";
    if (!name.empty()) out << " Name=\"" << name << "\"";
    if (components != 1) out << " NumberOfComponents=\"" << components << "\"";
    out << " format=\"" << (binary ? "binary" : "ascii") << "\">\n";
    if (binary) {
        const BinaryType binary_type(type);
        std::string bytes;
        bytes.reserve(count * static_cast<std::size_t>(binary_type.width));
        for (std::size_t i = 0; i < count; ++i) binary_type.append(bytes, value(i));
        std::string block;
        append_little_endian(block, bytes.size(), 8);
        out << "          " << base64(block + bytes) << "\n";
    } else {
        const bool integer = is_integer_type(type);
        for (std::size_t i = 0; i < count; ++i) {
            const double v = value(i);
            out << (i % kPerLine == 0 ? "          " : " ")
                << (integer ? integer_text(v) : number_text(v));
            if (i % kPerLine == kPerLine - 1 || i + 1 == count) out << "\n";
        }
    }
    out << "        </DataArray>\n";
}

void column_array(std::ostream& out, const std::string& name, const Column& c,
                  VtkEncoding encoding) {
    data_array(
        out, vtk_type(c.dtype), name, 1, c.values.size(),
        [&](std::size_t i) { return c.values[i]; }, encoding);
}

// Field data: one tuple each. Strings are VTK's ASCII form of a string array, the character
// codes of each string followed by a 0.
struct Field {
    std::string name;
    std::string type;  ///< "Float64", "Int64" or "String"
    std::vector<std::string> values;
};

std::string string_codes(const std::vector<std::string>& strings) {
    std::string out;
    for (const auto& s : strings) {
        for (unsigned char ch : s) {
            out += std::to_string(static_cast<int>(ch));
            out += ' ';
        }
        out += '0';
        out += ' ';
    }
    if (!out.empty()) out.pop_back();
    return out;
}

void field_data(std::ostream& out, const std::vector<Field>& fields) {
    out << "    <FieldData>\n";
    for (const auto& f : fields) {
        const bool text = f.type == "String";
        out << "      <" << (text ? "Array" : "DataArray") << " type=\"" << f.type << "\" Name=\""
            << f.name << "\" NumberOfTuples=\"" << f.values.size() << "\" format=\"ascii\">\n";
        out << "        ";
        if (text) {
            out << string_codes(f.values);
        } else {
            for (std::size_t i = 0; i < f.values.size(); ++i) out << (i ? " " : "") << f.values[i];
        }
        out << "\n      </" << (text ? "Array" : "DataArray") << ">\n";
    }
    out << "    </FieldData>\n";
}

// The cell and the snapshot's strain and step, in both files of a snapshot.
std::vector<Field> snapshot_fields(const Snapshot& s) {
    const auto num = [](double v) { return std::vector<std::string>{number_text(v)}; };
    return {{"TimeValue", "Float64", num(s.time())},
            {"time_measure", "String", {time_measure_name(s.measure)}},
            {"gamma", "Float64", num(s.gamma)},
            {"lambda", "Float64", num(s.lambda)},
            {"step", "Int64", {std::to_string(s.step)}},
            {"snapshot", "Int32", {std::to_string(s.index)}},
            {"l1", "Float64", num(s.cell.l1)},
            {"l2", "Float64", num(s.cell.l2)},
            {"offset", "Float64", num(s.cell.offset)},
            {"shear", "Float64", num(s.cell.shear)}};
}

// A cell array (Verts or Lines): VTK XML's offsets are where each cell ends.
void cell_array(std::ostream& out, const std::string& element,
                const std::vector<std::size_t>& connectivity,
                const std::vector<std::size_t>& offsets, VtkEncoding encoding) {
    out << "      <" << element << ">\n";
    for (const auto& [name, v] : {std::pair{"connectivity", &connectivity}, {"offsets", &offsets}})
        data_array(
            out, "Int64", name, 1, v->size(),
            [&](std::size_t i) { return static_cast<double>((*v)[i]); }, encoding);
    out << "      </" << element << ">\n";
}

void points(std::ostream& out, std::size_t n, const std::function<double(std::size_t)>& x,
            const std::function<double(std::size_t)>& y, VtkEncoding encoding) {
    out << "      <Points>\n";
    data_array(
        out, "Float64", "Points", 3, 3 * n,
        [&](std::size_t i) {
            const std::size_t k = i / 3;
            return i % 3 == 0 ? x(k) : i % 3 == 1 ? y(k) : 0.0;
        },
        encoding);
    out << "      </Points>\n";
}

// The string arrays are character codes: the same in words, for whoever reads the file. XML
// comments must not hold "--".
void comment(std::ostream& out, const Snapshot& s, const std::vector<std::string>& units) {
    std::string text = "time (TimeValue, the .pvd's timestep) = ";
    text += time_measure_name(s.measure);
    text += "; units:";
    for (std::size_t i = 0; i < units.size(); ++i) {
        text += i ? ", " : " ";
        text += units[i];
    }
    for (auto at = text.find("--"); at != std::string::npos; at = text.find("--", at))
        text.replace(at, 2, "- ");
    out << "    <!-- " << text << " -->\n";
}

std::string indexed_name(const char* stem, int index, const char* ext) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s_%04d.%s", stem, index, ext);
    return buf;
}

}  // namespace

std::string vtp_document(const Snapshot& s, VtkEncoding encoding) {
    const std::size_t n = s.size();
    const Column& x = s.column("x");
    const Column& y = s.column("y");
    // id and radius lead; x and y are the points, so they are not repeated as arrays.
    std::vector<std::pair<std::string, const Column*>> arrays{{"id", &s.column("id")},
                                                              {"radius", &s.column("r")}};
    for (const auto& c : s.columns)
        if (c.name != "id" && c.name != "r" && c.name != "x" && c.name != "y")
            arrays.emplace_back(c.name, &c);

    auto fields = snapshot_fields(s);
    Field units{"units", "String", {}};
    for (const auto& [name, c] : arrays) units.values.push_back(name + " [" + c->units + "]");
    fields.push_back(units);

    std::ostringstream out;
    out << header(encoding);
    comment(out, s, units.values);
    field_data(out, fields);
    out << "    <Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n
        << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
    // radius as the active scalars: ParaView's Point Gaussian can scale the disks by it at once.
    out << "      <PointData Scalars=\"radius\">\n";
    for (const auto& [name, c] : arrays) column_array(out, name, *c, encoding);
    out << "      </PointData>\n";
    points(
        out, n, [&](std::size_t k) { return x.values[k]; },
        [&](std::size_t k) { return y.values[k]; }, encoding);
    // One vertex per particle: without cells ParaView's Surface view shows nothing.
    std::vector<std::size_t> connectivity(n), offsets(n);
    for (std::size_t k = 0; k < n; ++k) connectivity[k] = k, offsets[k] = k + 1;
    cell_array(out, "Verts", connectivity, offsets, encoding);
    out << "    </Piece>\n  </PolyData>\n</VTKFile>\n";
    return out.str();
}

std::string cell_vtp_document(const Snapshot& s, VtkEncoding encoding) {
    const auto& c = s.cell;
    const double cx[] = {0.0, c.l1, c.l1 + c.offset, c.offset};
    const double cy[] = {0.0, 0.0, c.l2, c.l2};
    std::ostringstream out;
    out << header(encoding);
    field_data(out, snapshot_fields(s));
    out << "    <Piece NumberOfPoints=\"4\" NumberOfVerts=\"0\" NumberOfLines=\"1\" "
           "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
    points(
        out, 4, [&](std::size_t k) { return cx[k]; }, [&](std::size_t k) { return cy[k]; },
        encoding);
    cell_array(out, "Lines", {0, 1, 2, 3, 0}, {5}, encoding);
    out << "    </Piece>\n  </PolyData>\n</VTKFile>\n";
    return out.str();
}

std::string pvd_document(const std::vector<std::string>& files, const std::vector<double>& times) {
    std::ostringstream out;
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
        << "  <Collection>\n";
    for (std::size_t k = 0; k < files.size(); ++k)
        out << "    <DataSet timestep=\"" << number_text(times[k]) << "\" part=\"0\" file=\""
            << files[k] << "\"/>\n";
    out << "  </Collection>\n</VTKFile>\n";
    return out.str();
}

std::vector<VtkFile> vtk_files(const store::PayloadReader& reader, std::optional<int> snapshot,
                               VtkEncoding encoding) {
    std::vector<Snapshot> snaps;  // all read (and checked) before anything is returned
    for (int k : select_snapshots(reader, snapshot)) snaps.push_back(read_snapshot(reader, k));
    std::vector<VtkFile> out;
    std::vector<std::string> particles, cells;
    std::vector<double> times;
    for (const auto& s : snaps) {
        particles.push_back(indexed_name("snapshot", s.index, "vtp"));
        cells.push_back(indexed_name("cell", s.index, "vtp"));
        times.push_back(s.time());
        out.push_back({particles.back(), vtp_document(s, encoding)});
        out.push_back({cells.back(), cell_vtp_document(s, encoding)});
    }
    out.push_back({"particles.pvd", pvd_document(particles, times)});
    out.push_back({"cell.pvd", pvd_document(cells, times)});
    return out;
}

}  // namespace demlab::interop
