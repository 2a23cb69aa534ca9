#include "store/hdf5_handle.hpp"

#include <vector>

namespace demlab::store {
namespace {

std::recursive_mutex& hdf5_mutex() {
    static std::recursive_mutex mutex;
    return mutex;
}

herr_t collect_error(unsigned /*n*/, const H5E_error2_t* err, void* data) {
    auto* out = static_cast<std::vector<std::string>*>(data);
    if (err->desc != nullptr && err->desc[0] != '\0') {
        out->push_back(std::string(err->func_name ? err->func_name : "?") + ": " + err->desc);
    }
    return 0;
}

}  // namespace

Hdf5Lock::Hdf5Lock() : lock_(hdf5_mutex()) {
    // Per thread: the thread-safe HDF5 build keeps one error-reporting setting per thread.
    thread_local bool silenced = false;
    if (!silenced) {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        silenced = true;
    }
}

std::string take_hdf5_error_stack() {
    Hdf5Lock lock;
    std::vector<std::string> lines;
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &lines);
    H5Eclear2(H5E_DEFAULT);
    std::string joined;
    for (const auto& line : lines) {
        if (!joined.empty()) joined += "; ";
        joined += line;
    }
    return joined;
}

void throw_hdf5_error(const char* code, std::string_view what, const Hdf5Context& ctx) {
    std::string message(what);
    message += " failed for ";
    message += ctx.file.empty() ? "<no file>" : ctx.file;
    if (!ctx.object.empty()) message += ":" + ctx.object;
    const std::string stack = take_hdf5_error_stack();
    if (!stack.empty()) message += " (HDF5: " + stack + ")";
    throw Error(code, message);
}

}  // namespace demlab::store
