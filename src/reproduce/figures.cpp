#include "reproduce/figures.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "reproduce/figures_script.hpp"

namespace demlab::reproduce {

namespace {
std::string quoted(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}
}  // namespace

std::vector<std::string> figure_stems(const std::string& prefix) {
    return {prefix + "-series-ii",     prefix + "-series-iii", prefix + "-small-strain",
            prefix + "-sigma21-plane", prefix + "-rotations",  prefix + "-strengths"};
}

FigureResult make_figures(const std::filesystem::path& csv_dir,
                          const std::filesystem::path& figure_dir, const std::string& prefix,
                          const std::string& python) {
    FigureResult r;
    std::filesystem::create_directories(figure_dir);
    const auto script = csv_dir / "reproduction_figures.py";
    const auto log = csv_dir / "figures.log";
    {
        std::ofstream out(script);
        out << k_figures_script;
        if (!out) {
            r.error = "cannot write " + script.string();
            return r;
        }
    }
    const std::string cmd = quoted(python) + " " + quoted(script.string()) + " " +
                            quoted(csv_dir.string()) + " " + quoted(figure_dir.string()) + " " +
                            quoted(prefix) + " > " + quoted(log.string()) + " 2>&1";
    const int rc = std::system(cmd.c_str());
    for (const auto& stem : figure_stems(prefix))
        for (const char* ext : {".png", ".svg"})
            if (std::filesystem::exists(figure_dir / (stem + ext)))
                r.files.push_back(figure_dir / (stem + ext));
    r.ok = rc == 0 && r.files.size() == 2 * figure_stems(prefix).size();
    if (!r.ok) {
        std::ifstream in(log);
        std::stringstream ss;
        ss << in.rdbuf();
        r.error = python + " failed (exit " + std::to_string(rc) + "): " + ss.str();
    }
    return r;
}

}  // namespace demlab::reproduce
