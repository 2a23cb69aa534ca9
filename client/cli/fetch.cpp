#include "cli/fetch.hpp"

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "spec/sha256.hpp"

namespace demlab::client {

using nlohmann::json;

std::string problem_line(const json& e) {
    const std::string pointer = e.value("pointer", "");
    const std::string detail = e.value("detail", e.value("title", ""));
    // The schema's details already begin with their pointer ("/series: ..."): say it once.
    if (pointer.empty() || detail.rfind(pointer + ":", 0) == 0) return detail;
    return pointer + ": " + detail;
}

int report_error(const HttpResult& r) {
    auto j = json::parse(r.body, nullptr, false);
    if (j.is_object() && j.contains("code")) {
        std::cerr << "demlab: " << r.status << " " << j.value("code", "") << ": "
                  << j.value("detail", j.value("title", "")) << "\n";
        if (j.contains("errors")) {
            for (const auto& e : j["errors"]) std::cerr << "  " << problem_line(e) << "\n";
        }
    } else {
        std::cerr << "demlab: HTTP " << r.status << ": " << r.body.substr(0, 500) << "\n";
    }
    return 1;
}

std::string url_encode(const std::string& s) {
    std::string out;
    for (unsigned char c : s) {
        if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~' || c == ':') {
            out += static_cast<char>(c);
        } else {
            char buf[4];
            std::snprintf(buf, sizeof buf, "%%%02X", c);
            out += buf;
        }
    }
    return out;
}

int fetch_payload(HttpClient& c, const std::string& id, const std::string& out_path) {
    auto meta = c.request("GET", "/v1/results/" + url_encode(id));
    if (meta.status != 200) return report_error(meta);
    std::string want = json::parse(meta.body)["payload"].value("sha256", "");
    auto r = c.request("GET", "/v1/results/" + url_encode(id) + "/payload");
    if (r.status != 200) return report_error(r);
    std::string got = demlab::spec::sha256_hex(r.body);
    if (got != want) {
        std::cerr << "demlab: SHA-256 mismatch for " << id << ": catalog " << want
                  << ", downloaded " << got << "; nothing written\n";
        return 1;
    }
    std::string tmp = out_path + ".partial";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out.write(r.body.data(), static_cast<std::streamsize>(r.body.size()));
        if (!out) {
            std::cerr << "demlab: cannot write " << out_path << "\n";
            return 3;
        }
    }
    std::filesystem::rename(tmp, out_path);
    std::cerr << "demlab: wrote " << out_path << " (" << r.body.size() << " bytes, sha256 " << got
              << " verified)\n";
    return 0;
}

}  // namespace demlab::client
