#include "reproduce/void_data.hpp"

#include <set>

#include "store/payload_reader.hpp"

namespace demlab::reproduce {

std::vector<VoidSnapshot> read_void_cells(const std::filesystem::path& path) {
    const auto r = store::PayloadReader::open(path);
    std::set<std::string> groups;
    const std::string tail = "/void_cells/area";
    for (const auto& d : r.list())
        if (d.path.size() > tail.size() && d.path.rfind("/snapshots/", 0) == 0 &&
            d.path.compare(d.path.size() - tail.size(), tail.size(), tail) == 0)
            groups.insert(d.path.substr(0, d.path.size() - 5));  // drop "/area"
    std::vector<VoidSnapshot> out;
    for (const std::string& g : groups) {
        VoidSnapshot s;
        s.group = g;
        const auto a = r.attributes(g);
        s.gamma_start = a.at("gamma_start").get<double>();
        s.increment = a.at("increment").get<double>();
        s.mean_shear_increment = a.at("mean_shear_increment").get<double>();
        s.l1 = a.at("l1").get<double>();
        s.l2 = a.at("l2").get<double>();
        s.offset = a.at("offset").get<double>();
        s.vertices = a.at("vertices").get<std::int64_t>();
        s.edges = a.at("edges").get<std::int64_t>();
        s.faces = a.at("faces").get<std::int64_t>();
        s.pruned_vertices = a.at("pruned_vertices").get<std::int64_t>();
        s.non_disc_faces = a.at("non_disc_faces").get<std::int64_t>();
        const auto area = r.read(g + "/area").data, cx = r.read(g + "/centroid_x").data,
                   cy = r.read(g + "/centroid_y").data, ratio = r.read(g + "/shear_ratio").data,
                   valence = r.read(g + "/valence").data, off = r.read(g + "/vertex_offsets").data,
                   ids = r.read(g + "/vertex_ids").data;
        for (std::size_t k = 0; k < area.size(); ++k) {
            s.cells.push_back({area[k], cx[k], cy[k], ratio[k]});
            s.valence.push_back(static_cast<int>(valence[k]));
        }
        for (const double v : off) s.vertex_offsets.push_back(static_cast<std::int64_t>(v));
        for (const double v : ids) s.vertex_ids.push_back(static_cast<std::int32_t>(v));
        out.push_back(std::move(s));
    }
    return out;
}

void read_snapshot_positions(const std::filesystem::path& path, const std::string& void_group,
                             std::vector<double>& x, std::vector<double>& y) {
    const auto r = store::PayloadReader::open(path);
    const std::string snap = void_group.substr(0, void_group.rfind('/'));
    const auto id = r.read(snap + "/id").data, xs = r.read(snap + "/x").data,
               ys = r.read(snap + "/y").data;
    x.assign(id.size(), 0.0);
    y.assign(id.size(), 0.0);
    for (std::size_t k = 0; k < id.size(); ++k) {
        x[static_cast<std::size_t>(id[k])] = xs[k];
        y[static_cast<std::size_t>(id[k])] = ys[k];
    }
}

}  // namespace demlab::reproduce
