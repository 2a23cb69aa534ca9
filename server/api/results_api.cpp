// Endpoints of the results resource: summary, dataset slices, the HDF5 payload.
#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>
#include <variant>

#include "api/problem.hpp"
#include "api/router.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

using nlohmann::json;

namespace {

struct Found {
    catalog::JobRow job;
    catalog::ResultRow result;
};

/// The job and its result, or the problem reply explaining why there is none.
/// `need_payload`: the endpoint reads the payload file, which retention may have deleted (410).
std::variant<Found, Response> find_result(const std::string& id, Services& svc, const Caller& who,
                                          bool need_payload = true) {
    auto job = svc.catalog.get_job(id);
    if (!job || !may_read(svc, who, job->owner)) {
        return problem(404, spec::codes::not_found, "Job not found", "no job with id '" + id + "'");
    }
    if (job->state != "succeeded") {
        return problem(409, spec::codes::conflict, "No result",
                       "job '" + id + "' is " + job->state +
                           "; results exist only for "
                           "succeeded jobs",
                       {{"state", job->state}});
    }
    if (need_payload && job->purged_at) {
        return problem(410, spec::codes::gone, "Gone",
                       "the payload of job '" + id + "' was deleted by the retention policy at " +
                           rfc3339(*job->purged_at) + "; its summary is still at /v1/results/" + id,
                       {{"purged_at", rfc3339(*job->purged_at)}});
    }
    auto res = svc.catalog.get_result(id);
    if (!res) {
        return problem(500, spec::codes::payload_integrity, "Result missing",
                       "the catalog has no result row for succeeded job '" + id + "'");
    }
    return Found{*job, *res};
}

std::optional<std::pair<std::uint64_t, std::uint64_t>> parse_range(const std::string& s) {
    auto colon = s.find(':');
    if (colon == std::string::npos) return std::nullopt;
    auto num = [](const std::string& x) -> std::optional<std::uint64_t> {
        std::uint64_t v = 0;
        auto [p, ec] = std::from_chars(x.data(), x.data() + x.size(), v);
        if (ec != std::errc() || p != x.data() + x.size()) return std::nullopt;
        return v;
    };
    auto a = num(s.substr(0, colon));
    auto b = num(s.substr(colon + 1));
    if (!a || !b || *a >= *b) return std::nullopt;
    return std::make_pair(*a, *b);
}

bool safe_dataset_path(const std::string& p) {
    if (p.empty() || p.size() > 256 || p.front() == '/') return false;
    std::size_t start = 0;
    for (;;) {
        auto slash = p.find('/', start);
        std::string part = p.substr(start, slash == std::string::npos ? slash : slash - start);
        if (part.empty() || part == "." || part == "..") return false;
        for (char c : part) {
            bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '_' || c == '-' || c == '.';
            if (!ok) return false;
        }
        if (slash == std::string::npos) return true;
        start = slash + 1;
    }
}

std::string fmt_num(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

}  // namespace

Response handle_result(const std::string& id, Services& svc, const Caller& who) {
    auto f = find_result(id, svc, who, false);
    if (auto* r = std::get_if<Response>(&f)) return *r;
    auto& [job, res] = std::get<Found>(f);
    json body = {{"job_id", id},
                 {"summary", res.summary},
                 {"payload",
                  {{"size_bytes", res.payload_size},
                   {"sha256", res.payload_sha256},
                   {"href", "/v1/results/" + id + "/payload"},
                   {"purged_at", job.purged_at ? json(rfc3339(*job.purged_at)) : json(nullptr)}}},
                 {"provenance",
                  {{"code_version", res.code_version},
                   {"spec_hash", job.spec_hash},
                   {"seed", job.index.seed ? json(*job.index.seed) : json(nullptr)},
                   {"wall_time_s", res.wall_time_s},
                   {"steps", res.steps},
                   {"attempts", job.attempts}}},
                 {"spec", json::parse(job.spec, nullptr, false)},
                 {"links",
                  {{"job", "/v1/jobs/" + id},
                   {"payload", "/v1/results/" + id + "/payload"},
                   {"data", "/v1/results/" + id + "/data/"}}}};
    auto r = json_reply(200, body);
    r.set("ETag", "\"" + res.payload_sha256 + "\"");
    return r;
}

Response handle_payload(const Request& req, const std::string& id, Services& svc,
                        const Caller& who) {
    auto f = find_result(id, svc, who);
    if (auto* r = std::get_if<Response>(&f)) return *r;
    auto& res = std::get<Found>(f).result;
    std::filesystem::path file = svc.config.data_dir / res.payload_path;
    std::error_code ec;
    auto size = std::filesystem::file_size(file, ec);
    if (ec) {
        svc.catalog.flag_integrity(id);
        return problem(500, spec::codes::payload_integrity, "Payload missing",
                       "the payload of job '" + id +
                           "' is missing from the data directory; "
                           "the job has been flagged");
    }
    // Verify the SHA-256 against the catalog before serving; remember files already verified
    // (same size and mtime) so repeated range requests do not rehash.
    auto mtime = std::filesystem::last_write_time(file, ec).time_since_epoch().count();
    std::string key = file.string() + "|" + std::to_string(size) + "|" + std::to_string(mtime);
    bool verified = false;
    {
        std::lock_guard lk(svc.verified_mu);
        auto it = svc.verified.find(key);
        verified = it != svc.verified.end() && it->second == res.payload_sha256;
    }
    if (!verified) {
        std::string actual = sha256_file_hex(file);
        if (actual != res.payload_sha256 || static_cast<std::int64_t>(size) != res.payload_size) {
            svc.catalog.flag_integrity(id);
            return problem(500, spec::codes::payload_integrity, "Payload integrity check failed",
                           "the payload of job '" + id +
                               "' does not match the SHA-256 in the "
                               "catalog; the job has been flagged",
                           {{"expected_sha256", res.payload_sha256}});
        }
        std::lock_guard lk(svc.verified_mu);
        svc.verified[key] = res.payload_sha256;
    }
    std::string etag = "\"" + res.payload_sha256 + "\"";
    // also "*": the payload exists (RFC 9110 13.1.2)
    if (req.if_none_match(etag)) return not_modified(etag);
    std::uint64_t begin = 0, end = size;  // [begin, end)
    int status = 200;
    std::string range = req.header("Range");
    if (!range.empty()) {
        auto bad = [&] {
            auto r = problem(416, spec::codes::range_not_satisfiable, "Range not satisfiable",
                             "only one byte range within the " + std::to_string(size) +
                                 "-byte payload is supported, e.g. 'bytes=0-1023'");
            r.set("Content-Range", "bytes */" + std::to_string(size));
            return r;
        };
        if (range.rfind("bytes=", 0) != 0 || range.find(',') != std::string::npos) return bad();
        std::string spec = range.substr(6);
        auto dash = spec.find('-');
        if (dash == std::string::npos) return bad();
        std::string a = spec.substr(0, dash), b = spec.substr(dash + 1);
        auto num = [](const std::string& x) -> std::optional<std::uint64_t> {
            std::uint64_t v = 0;
            auto [p, e] = std::from_chars(x.data(), x.data() + x.size(), v);
            if (x.empty() || e != std::errc() || p != x.data() + x.size()) return std::nullopt;
            return v;
        };
        if (a.empty()) {  // suffix: last N bytes
            auto n = num(b);
            if (!n || *n == 0) return bad();
            begin = size - std::min<std::uint64_t>(*n, size);
        } else {
            auto x = num(a);
            if (!x || *x >= size) return bad();
            begin = *x;
            if (!b.empty()) {
                auto y = num(b);
                if (!y || *y < *x) return bad();
                end = std::min<std::uint64_t>(*y + 1, size);
            }
        }
        status = 206;
    }
    Response r;
    r.status = status;
    r.set("Content-Type", "application/x-hdf5");
    r.set("ETag", etag);
    r.set("Accept-Ranges", "bytes");
    r.set("Content-Disposition", "attachment; filename=\"" + id + ".h5\"");
    if (status == 206) {
        r.set("Content-Range", "bytes " + std::to_string(begin) + "-" + std::to_string(end - 1) +
                                   "/" + std::to_string(size));
    }
    // Streamed by the front end (HEAD gets the same Content-Length and no bytes).
    r.file = api::FileBody{file, begin, end - begin};
    return r;
}

Response handle_data_list(const std::string& id, Services& svc, const Caller& who) {
    auto f = find_result(id, svc, who);
    if (auto* r = std::get_if<Response>(&f)) return *r;
    auto& res = std::get<Found>(f).result;
    json items = json::array();
    for (const auto& d : svc.payloads->list(svc.config.data_dir / res.payload_path)) {
        items.push_back({{"path", d.path},
                         {"dims", d.dims},
                         {"dtype", d.dtype},
                         {"units", d.units},
                         {"description", d.description}});
    }
    return json_reply(200, {{"job_id", id}, {"datasets", items}});
}

namespace {

// The header row pandas and spreadsheets expect, in `demlab export`'s "name [units]" form: a 1-D
// dataset is one column named after it, a 2-D one is name_<column> for each column of the slice.
std::string csv_header(const std::string& dataset, const std::string& units, bool two_d,
                       std::uint64_t first_col, std::uint64_t cols) {
    const std::string base = dataset.substr(dataset.rfind('/') + 1);
    const std::string suffix = units.empty() ? std::string() : " [" + units + "]";
    std::string out;
    for (std::uint64_t j = 0; j < cols; ++j) {
        if (j) out += ',';
        out += base;
        if (two_d) {
            out += '_';
            out += std::to_string(first_col + j);
        }
        out += suffix;
    }
    out += '\n';
    return out;
}

}  // namespace

Response handle_data(const Request& req, const Target& t, const std::string& id,
                     std::string dataset, Services& svc, const Caller& who) {
    // h5py names datasets by absolute path ("/timeseries/sigma21"): accept that form too.
    dataset.erase(0, std::min(dataset.find_first_not_of('/'), dataset.size()));
    if (!safe_dataset_path(dataset)) {
        return problem(400, spec::codes::bad_query_parameter, "Invalid dataset path",
                       "dataset paths are '/'-separated names of [A-Za-z0-9_.-] without '.' or "
                       "'..' segments",
                       {{"pointer", "/dataset"}});
    }
    auto f = find_result(id, svc, who);
    if (auto* r = std::get_if<Response>(&f)) return *r;
    auto& res = std::get<Found>(f).result;
    std::filesystem::path file = svc.config.data_dir / res.payload_path;
    auto listing = svc.payloads->list(file);
    const DatasetInfo* info = nullptr;
    for (const auto& d : listing) {
        std::string p = d.path;
        if (!p.empty() && p.front() == '/') p.erase(0, 1);
        if (p == dataset) info = &d;
    }
    if (!info) {
        json names = json::array();
        for (const auto& d : listing) names.push_back(d.path);
        return problem(404, spec::codes::not_found, "Dataset not found",
                       "the payload of job '" + id + "' has no dataset '" + dataset + "'",
                       {{"available", names}});
    }
    if (info->dims.size() > 2) {
        return problem(406, spec::codes::not_acceptable, "Not acceptable",
                       "dataset '" + dataset + "' has " + std::to_string(info->dims.size()) +
                           " dimensions; only 1-D and 2-D datasets are served as JSON/CSV, "
                           "download the payload for the rest");
    }
    std::uint64_t rows = info->dims.empty() ? 1 : info->dims[0];
    std::uint64_t cols = info->dims.size() >= 2 ? info->dims[1] : 1;
    std::pair<std::uint64_t, std::uint64_t> rr{0, rows}, cr{0, cols};
    for (auto [name, total, out] : {std::tuple{"rows", rows, &rr}, std::tuple{"cols", cols, &cr}}) {
        if (auto v = t.get(name)) {
            auto p = parse_range(*v);
            if (!p || p->second > total) {
                return problem(400, spec::codes::bad_query_parameter, "Invalid slice",
                               std::string("'") + name + "=" + *v +
                                   "' is outside the dataset; "
                                   "allowed: a:b with 0 <= a < b <= " +
                                   std::to_string(total),
                               {{"parameter", name}, {"allowed", "0:" + std::to_string(total)}});
            }
            *out = *p;
        }
    }
    bool csv = t.get("format").value_or("") == "csv" ||
               req.header("Accept").find("text/csv") != std::string::npos;
    // The payload is immutable: its hash and the slice name the answer.
    // Built with += : GCC 12 warns falsely (-Wrestrict) on chains of literal + temporary.
    std::string slice = dataset;
    for (const auto v : {rr.first, rr.second, cr.first, cr.second}) {
        slice += '|';
        slice += std::to_string(v);
    }
    slice += csv ? "|csv" : "|json";
    std::string etag(1, '"');
    etag += res.payload_sha256.substr(0, 32);
    etag += '-';
    etag += std::to_string(std::hash<std::string>{}(slice));
    etag += '"';
    if (req.if_none_match(etag)) return not_modified(etag);
    // The same slice again (a dashboard's many viewers): the answer made the first time.
    std::string answer_key = res.payload_sha256;
    answer_key += '|';
    answer_key += slice;
    if (auto kept = svc.payloads->rendered(answer_key)) {
        Response r;
        r.status = 200;
        r.body = kept->body;
        r.set("Content-Type", kept->content_type);
        r.set("ETag", etag);
        return r;
    }
    const auto keep = [&](Response r) {
        svc.payloads->keep_rendered(answer_key,
                                    std::make_shared<const RenderedAnswer>(
                                        RenderedAnswer{r.header("Content-Type"), r.body}));
        return r;
    };
    Block b = svc.payloads->read(file, info->path, rr.first, rr.second, cr.first, cr.second);
    std::uint64_t nr = rr.second - rr.first, nc = info->dims.size() >= 2 ? cr.second - cr.first : 1;
    if (csv) {
        std::string out = csv_header(dataset, info->units, info->dims.size() >= 2, cr.first, nc);
        for (std::uint64_t i = 0; i < nr; ++i) {
            for (std::uint64_t j = 0; j < nc; ++j) {
                if (j) out += ',';
                out += fmt_num(b.values[i * nc + j]);
            }
            out += '\n';
        }
        Response r;
        r.status = 200;
        r.body = std::move(out);
        r.set("Content-Type", "text/csv");
        r.set("ETag", etag);
        return keep(std::move(r));
    }
    json data = json::array();
    for (std::uint64_t i = 0; i < nr; ++i) {
        if (info->dims.size() >= 2) {
            json row = json::array();
            for (std::uint64_t j = 0; j < nc; ++j) row.push_back(b.values[i * nc + j]);
            data.push_back(std::move(row));
        } else {
            data.push_back(b.values[i]);
        }
    }
    Response r = json_reply(200, {{"dataset", dataset},
                                  {"dims", info->dims},
                                  {"rows", {rr.first, rr.second}},
                                  {"cols", {cr.first, cr.second}},
                                  {"dtype", info->dtype},
                                  {"units", info->units},
                                  {"description", info->description},
                                  {"data", data}});
    r.set("ETag", etag);
    return keep(std::move(r));
}

}  // namespace demlab::server::api
