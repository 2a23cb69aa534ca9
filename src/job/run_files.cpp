#include "job/run_files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace demlab::job {

namespace {

[[noreturn]] void fail(const std::string& what, const std::filesystem::path& p) {
    throw std::runtime_error(what + " " + p.string() + ": " + std::strerror(errno));
}

}  // namespace

void write_text_atomically(const std::filesystem::path& path, const std::string& text,
                           bool durable) {
    // The pid in the temporary's name keeps two writers (a stale attempt and a new one) from
    // interleaving bytes in one temporary.
    std::filesystem::path tmp = path.string() + ".tmp" + std::to_string(::getpid());
    int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) fail("cannot create", tmp);
    const char* p = text.data();
    std::size_t left = text.size();
    while (left > 0) {
        ssize_t n = ::write(fd, p, left);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            ::close(fd);
            fail("cannot write", tmp);
        }
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    if (durable && ::fsync(fd) != 0) {
        ::close(fd);
        fail("cannot fsync", tmp);
    }
    if (::close(fd) != 0) fail("cannot close", tmp);
    if (::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot rename onto", path);
    if (durable) {
        auto dir = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
        int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (dfd >= 0) {
            ::fsync(dfd);
            ::close(dfd);
        }
    }
}

std::optional<nlohmann::json> read_json_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return std::nullopt;
    std::stringstream ss;
    ss << in.rdbuf();
    auto j = nlohmann::json::parse(ss.str(), nullptr, false);
    if (j.is_discarded() || !j.is_object()) return std::nullopt;
    return j;
}

nlohmann::json progress_to_json(const run::Progress& p) {
    nlohmann::json j = {{"fraction", p.fraction}, {"strain", p.strain},
                        {"step", p.step},         {"planned_steps", p.planned_steps},
                        {"eta_s", p.eta_s},       {"particle_steps_per_s", p.particle_steps_per_s},
                        {"stage", p.stage}};
    if (p.gamma) j["gamma"] = *p.gamma;
    if (p.sigma21) j["sigma21"] = *p.sigma21;
    return j;
}

run::Progress progress_from_json(const nlohmann::json& j) {
    run::Progress p;
    p.fraction = j.value("fraction", 0.0);
    p.strain = j.value("strain", 0.0);
    p.step = j.value("step", std::int64_t{0});
    p.planned_steps = j.value("planned_steps", std::int64_t{0});
    p.eta_s = j.value("eta_s", 0.0);
    p.particle_steps_per_s = j.value("particle_steps_per_s", 0.0);
    p.stage = j.value("stage", std::string());
    if (j.contains("gamma") && j["gamma"].is_number()) p.gamma = j["gamma"].get<double>();
    if (j.contains("sigma21") && j["sigma21"].is_number()) p.sigma21 = j["sigma21"].get<double>();
    return p;
}

nlohmann::json result_succeeded(const run::Result& r) {
    return {{"outcome", "succeeded"},
            {"summary", r.summary},
            {"steps", r.steps},
            {"wall_time_s", r.wall_time_s},
            {"payload", r.payload.string()}};
}

nlohmann::json result_failed(const std::string& code, const std::string& kind,
                             const std::string& message) {
    return {{"outcome", "failed"}, {"code", code}, {"kind", kind}, {"message", message}};
}

nlohmann::json result_interrupted() { return {{"outcome", "interrupted"}}; }

}  // namespace demlab::job
