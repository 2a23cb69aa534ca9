#pragma once
// Whole files and streams as text (specs, campaign bodies).
#include <fstream>
#include <istream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace demlab::client {

inline std::string read_stream(std::istream& in) {
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

/// Throws std::invalid_argument (a usage error) when the file cannot be read.
inline std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::invalid_argument("cannot read '" + path + "'");
    return read_stream(in);
}

}  // namespace demlab::client
