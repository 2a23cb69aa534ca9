#include "cli/suggest.hpp"

#include <algorithm>
#include <vector>

namespace demlab::client {

std::size_t edit_distance(const std::string& a, const std::string& b) {
    // Optimal string alignment: three rows of the dynamic programme are enough.
    std::vector<std::size_t> two_back(b.size() + 1), back(b.size() + 1), row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) back[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            row[j] = std::min({back[j] + 1, row[j - 1] + 1, back[j - 1] + cost});
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
                row[j] = std::min(row[j], two_back[j - 2] + 1);
        }
        two_back.swap(back);
        back.swap(row);
    }
    return back[b.size()];
}

std::optional<std::string> unknown_command_hint(const CLI::App& app, int argc, char** argv) {
    std::string word;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--server" || arg == "--token") {
            ++i;  // the option's value
            continue;
        }
        if (arg.rfind("-", 0) == 0) continue;
        word = arg;
        break;
    }
    if (word.empty()) return std::nullopt;
    std::vector<std::string> names;
    for (const auto* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
        if (sub->get_name() == word) return std::nullopt;  // a real subcommand: CLI11's error
        names.push_back(sub->get_name());
    }
    std::size_t best = word.size();
    for (const auto& n : names) best = std::min(best, edit_distance(word, n));
    std::string msg = "demlab: '" + word + "' is not a demlab command.";
    std::vector<std::string> near;
    for (const auto& n : names) {
        // Close enough to be a typo: at most a third of the word's letters wrong.
        if (edit_distance(word, n) == best && best <= std::max<std::size_t>(1, word.size() / 3))
            near.push_back(n);
    }
    if (!near.empty()) {
        msg += " Did you mean";
        for (std::size_t k = 0; k < near.size(); ++k) msg += (k ? " or '" : " '") + near[k] + "'";
        msg += "?";
    }
    msg += "\nCommands:";
    for (const auto& n : names) msg += " " + n;
    msg += "\nSee 'demlab --help'.";
    return msg;
}

}  // namespace demlab::client
