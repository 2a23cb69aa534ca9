#pragma once
// Reads what the cross-check needs from a LAMMPS log file: the thermo table of the (single) run,
// its "Loop time", and "DEMLAB <key> <value>" lines that the generated inputs print.
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace demlab::crosscheck {

struct LammpsLog {
    std::vector<std::string> columns;       ///< thermo header ("Step", "c_p[4]", ...)
    std::vector<std::vector<double>> rows;  ///< thermo rows, one per output step
    double loop_seconds = -1.0;             ///< "Loop time of T on P procs for N steps"
    std::int64_t loop_steps = -1;
    int procs = 0;
    double cpu_percent = -1.0;  ///< "P% CPU use with ..." (loop CPU / loop wall)
    std::map<std::string, double> section_seconds;  ///< timing breakdown: Pair, Neigh, Comm, ...
    std::map<std::string, double> values;           ///< from lines "DEMLAB key value"

    /// Index of a thermo column; throws std::runtime_error naming it when absent.
    std::size_t column(std::string_view name) const;
};

/// Throws std::runtime_error with the LAMMPS message when the log contains an "ERROR" line, or
/// when it has no thermo table or no loop time (the run did not finish).
LammpsLog parse_lammps_log(std::string_view text);

/// Reads a whole file; throws std::runtime_error naming it if it cannot be read.
std::string read_text_file(const std::string& path);

}  // namespace demlab::crosscheck
