#include "lammps_log.hpp"

#include <charconv>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace demlab::crosscheck {

namespace {
std::vector<std::string_view> tokens(std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        const std::size_t j = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
        if (i > j) out.push_back(line.substr(j, i - j));
    }
    return out;
}

bool to_double(std::string_view s, double& v) {
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && p == s.data() + s.size();
}
}  // namespace

std::size_t LammpsLog::column(std::string_view name) const {
    for (std::size_t i = 0; i < columns.size(); ++i)
        if (columns[i] == name) return i;
    throw std::runtime_error("LAMMPS log: thermo column '" + std::string(name) + "' not found");
}

LammpsLog parse_lammps_log(std::string_view text) {
    LammpsLog log;
    bool in_table = false;
    bool table_done = false;
    while (!text.empty()) {
        const auto nl = text.find('\n');
        std::string_view line = text.substr(0, nl);
        text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
        if (line.starts_with("ERROR"))
            throw std::runtime_error("LAMMPS failed: " + std::string(line));
        const auto tok = tokens(line);
        if (tok.empty()) continue;
        if (tok[0] == "DEMLAB" && tok.size() == 3) {
            double v = 0.0;
            if (to_double(tok[2], v)) log.values[std::string(tok[1])] = v;
            continue;
        }
        if (tok[0] == "Loop" && tok.size() >= 10 && tok[1] == "time") {
            // Loop time of T on P procs for N steps with M atoms
            double t = 0.0, p = 0.0, n = 0.0;
            if (to_double(tok[3], t) && to_double(tok[5], p) && to_double(tok[8], n)) {
                log.loop_seconds = t;
                log.procs = static_cast<int>(p);
                log.loop_steps = static_cast<std::int64_t>(n);
            }
            in_table = false;
            table_done = true;
            continue;
        }
        if (tok.size() >= 3 && tok[1] == "CPU" && tok[2] == "use" && tok[0].ends_with("%")) {
            double v = 0.0;
            if (to_double(tok[0].substr(0, tok[0].size() - 1), v)) log.cpu_percent = v;
            continue;
        }
        if (table_done && tok.size() >= 4 && tok[1] == "|") {
            // "Pair    | min | avg | max | %varavg | %total": keep the average
            double v = 0.0;
            if (tok[0] != "Section" && tok.size() >= 6 && to_double(tok[4], v))
                log.section_seconds[std::string(tok[0])] = v;
            continue;
        }
        if (!table_done && tok[0] == "Step") {
            log.columns.assign(tok.begin(), tok.end());
            in_table = true;
            continue;
        }
        if (in_table && tok.size() == log.columns.size()) {
            std::vector<double> row(tok.size());
            bool numeric = true;
            for (std::size_t i = 0; i < tok.size() && numeric; ++i)
                numeric = to_double(tok[i], row[i]);
            if (numeric) log.rows.push_back(std::move(row));
        }
    }
    if (log.columns.empty() || log.rows.empty())
        throw std::runtime_error("LAMMPS log: no thermo table (the run did not start)");
    if (log.loop_seconds < 0.0)
        throw std::runtime_error("LAMMPS log: no 'Loop time' line (the run did not finish)");
    return log;
}

std::string read_text_file(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read " + path);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}

}  // namespace demlab::crosscheck
