// What a checkpoint's payload flush costs against the size of the partial payload (issue 26,
// item 7): a partial of about `--mb` MB (96-column profile tables, as the runner writes them),
// then `--flushes` checkpoint intervals of `--rows` new rows each, every one ended by flush().
// Prints the median and the largest flush time, and, for comparison, what a design that copied
// the partial at every checkpoint would pay (copy_file + fsync of the whole file).
//
//   build/bench/checkpoint_flush --mb 2 --dir /var/tmp
//   build/bench/checkpoint_flush --mb 200 --dir /var/tmp

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "store/atomic_file.hpp"
#include "store/payload_writer.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    double mb = 2;
    int flushes = 20, rows = 20;
    std::filesystem::path dir = std::filesystem::temp_directory_path();
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--mb") mb = std::atof(argv[i + 1]);
        if (a == "--flushes") flushes = std::atoi(argv[i + 1]);
        if (a == "--rows") rows = std::atoi(argv[i + 1]);
        if (a == "--dir") dir = argv[i + 1];
    }
    constexpr int kTables = 20, kWidth = 96;
    const auto final_path = dir / ("checkpoint_flush_bench_" + std::to_string(::getpid()) + ".h5");
    demlab::store::RootInfo info{"{}", "bench", 1, "bench", "I", ""};
    auto w = demlab::store::PayloadWriter::create(final_path, info);
    for (int t = 0; t < kTables; ++t)
        w.create_table("/profiles/p" + std::to_string(t), kWidth, {"1", "bench profile"});
    std::vector<double> row(kWidth, 0.5);
    auto append_rows = [&](int n) {
        for (int r = 0; r < n; ++r)
            for (int t = 0; t < kTables; ++t) {
                row[0] += 1;
                w.append_row("/profiles/p" + std::to_string(t), row);
            }
    };
    const int fill_rows = static_cast<int>(mb * 1e6 / (kTables * kWidth * 8.0));
    append_rows(fill_rows);
    w.flush();
    std::vector<double> flush_s;
    for (int k = 0; k < flushes; ++k) {
        append_rows(rows);
        const auto t0 = Clock::now();
        w.flush();
        flush_s.push_back(seconds_since(t0));
    }
    const auto partial = demlab::store::partial_path_for(final_path);
    const double size_mb = static_cast<double>(std::filesystem::file_size(partial)) / 1e6;
    // The copying alternative: a durable copy of the partial at every checkpoint.
    std::vector<double> copy_s;
    const auto copy = dir / ("checkpoint_flush_bench_copy_" + std::to_string(::getpid()));
    for (int k = 0; k < 3; ++k) {
        const auto t0 = Clock::now();
        std::filesystem::copy_file(partial, copy,
                                   std::filesystem::copy_options::overwrite_existing);
        demlab::store::fsync_file(copy);
        copy_s.push_back(seconds_since(t0));
    }
    std::filesystem::remove(copy);
    w.finalize(0, 0);
    std::filesystem::remove(final_path);
    std::printf(
        "partial %.1f MB: flush median %.2f ms, max %.2f ms (%d flushes of %d rows x %d tables); "
        "copy+fsync of the partial %.1f ms\n",
        size_mb, 1e3 * median(flush_s), 1e3 * *std::max_element(flush_s.begin(), flush_s.end()),
        flushes, rows, kTables, 1e3 * median(copy_s));
    return 0;
}
