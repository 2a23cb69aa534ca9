#pragma once
// Figures of the report: the Python script (reproduction_figures.py, compiled into the binary so
// that an installed demlab needs no source tree) is written next to the CSV and run with the
// interpreter that has matplotlib (Debian's /usr/bin/python3 by default).

#include <filesystem>
#include <string>
#include <vector>

namespace demlab::reproduce {

struct FigureResult {
    bool ok = false;
    std::string error;                         ///< the interpreter's complaint when !ok
    std::vector<std::filesystem::path> files;  ///< PNG and SVG written
};

/// Figure stems written: <prefix>-series-ii, -series-iii, -small-strain, -sigma21-plane,
/// -rotations, -strengths (each .png and .svg).
std::vector<std::string> figure_stems(const std::string& prefix);

FigureResult make_figures(const std::filesystem::path& csv_dir,
                          const std::filesystem::path& figure_dir, const std::string& prefix,
                          const std::string& python = "/usr/bin/python3");

}  // namespace demlab::reproduce
