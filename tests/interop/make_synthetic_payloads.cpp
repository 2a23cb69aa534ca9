// Writes the export tests' hand-made payloads into DIR for check_vtk.py (a ctest of its own, so
// that it can be skipped where python3-vtk9 is missing): DIR/series_i.h5 (two snapshots in
// strongly sheared cells, gamma = lambda) and DIR/series_iii.h5 (three snapshots at gamma 0 with
// lambda increasing, a different particle count). Usage: make_synthetic_payloads DIR
#include <exception>
#include <filesystem>
#include <iostream>

#include "synthetic_payload.hpp"

int main(int argc, char** argv) {
    if (argc != 2) {
        std::cerr << "usage: make_synthetic_payloads DIR\n";
        return 2;
    }
    try {
        const std::filesystem::path dir = argv[1];
        std::filesystem::create_directories(dir);
        for (const auto* name : {"series_i.h5", "series_iii.h5"})
            std::filesystem::remove(dir / name);
        demlab::test::write_synthetic_payload(dir / "series_i.h5");
        demlab::test::write_synthetic_series_iii_payload(dir / "series_iii.h5");
    } catch (const std::exception& e) {
        std::cerr << "make_synthetic_payloads: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
