#pragma once
// "Did you mean ...?" for a mistyped subcommand (`demlab sumbit`).
#include <CLI/CLI.hpp>
#include <optional>
#include <string>

namespace demlab::client {

/// Levenshtein distance (insertions, deletions, substitutions; a swap of neighbours counts 1).
std::size_t edit_distance(const std::string& a, const std::string& b);

/// When the first word after the global options names no subcommand of `app`, the message that
/// says so and names the nearest ones; nullopt when there is no such word (CLI11 explains).
std::optional<std::string> unknown_command_hint(const CLI::App& app, int argc, char** argv);

}  // namespace demlab::client
