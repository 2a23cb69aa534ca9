#pragma once
// RAII for HDF5 C API identifiers, the process-wide HDF5 lock and the error-stack-to-exception
// helper. HDF5 (even the thread-safe build) keeps global state, and the handles we hold are only
// safe if every call that touches them is serialised: every function of this module takes
// `Hdf5Lock` before any H5* call, including the close calls in the handle destructors.

#include <hdf5.h>

#include <mutex>
#include <string>
#include <string_view>
#include <utility>

#include "store/error.hpp"

namespace demlab::store {

/// Guard of the one process-wide (recursive) HDF5 mutex. Also switches off HDF5's automatic error
/// printing for the calling thread (the error stack is per thread in thread-safe builds).
class Hdf5Lock {
  public:
    Hdf5Lock();
    Hdf5Lock(const Hdf5Lock&) = delete;
    Hdf5Lock& operator=(const Hdf5Lock&) = delete;

  private:
    std::unique_lock<std::recursive_mutex> lock_;
};

/// Move-only owner of one hid_t, closed with `Close` (H5Fclose, H5Dclose, ...).
template <herr_t (*Close)(hid_t)>
class Handle {
  public:
    Handle() = default;
    explicit Handle(hid_t id) : id_(id) {}
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
    Handle& operator=(Handle&& other) noexcept {
        if (this != &other) {
            reset();
            id_ = std::exchange(other.id_, H5I_INVALID_HID);
        }
        return *this;
    }
    ~Handle() { reset(); }

    hid_t get() const { return id_; }
    bool valid() const { return id_ >= 0; }
    /// Closes the identifier (errors on close are ignored here; use `close()` to see them).
    void reset() noexcept {
        if (id_ >= 0) {
            Hdf5Lock lock;
            Close(id_);
            id_ = H5I_INVALID_HID;
        }
    }
    /// Closes the identifier and reports whether HDF5 accepted the close.
    bool close() noexcept {
        if (id_ < 0) return true;
        Hdf5Lock lock;
        const herr_t rc = Close(std::exchange(id_, H5I_INVALID_HID));
        return rc >= 0;
    }

  private:
    hid_t id_ = H5I_INVALID_HID;
};

using FileHandle = Handle<H5Fclose>;
using GroupHandle = Handle<H5Gclose>;
using DatasetHandle = Handle<H5Dclose>;
using DataspaceHandle = Handle<H5Sclose>;
using AttributeHandle = Handle<H5Aclose>;
using TypeHandle = Handle<H5Tclose>;
using PlistHandle = Handle<H5Pclose>;
using ObjectHandle = Handle<H5Oclose>;

/// Where an HDF5 call went wrong: the file and the object path inside it (for messages).
struct Hdf5Context {
    std::string file;
    std::string object;
};

/// Reads and clears the calling thread's HDF5 error stack; returns the descriptions, innermost
/// (root cause) last, joined with "; ". Empty when the stack is empty.
std::string take_hdf5_error_stack();

/// Throws Error(`code`, "<what> failed for <file>:<object>: <HDF5 error stack>").
[[noreturn]] void throw_hdf5_error(const char* code, std::string_view what, const Hdf5Context& ctx);

/// Returns `id` if it is valid, otherwise throws via throw_hdf5_error.
inline hid_t check_id(hid_t id, std::string_view what, const Hdf5Context& ctx,
                      const char* code = codes::io) {
    if (id < 0) throw_hdf5_error(code, what, ctx);
    return id;
}

/// Throws via throw_hdf5_error when `status` is negative.
inline void check_status(herr_t status, std::string_view what, const Hdf5Context& ctx,
                         const char* code = codes::io) {
    if (status < 0) throw_hdf5_error(code, what, ctx);
}

/// Result of an H5*exists-style call (positive = true, 0 = false); throws on negative values.
inline bool check_tri(htri_t value, std::string_view what, const Hdf5Context& ctx) {
    if (value < 0) throw_hdf5_error(codes::io, what, ctx);
    return value > 0;
}

}  // namespace demlab::store
