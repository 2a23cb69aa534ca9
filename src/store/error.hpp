#pragma once
// Errors thrown by demlab::store. Every error carries a stable code (listed in proto/problems.md)
// and a message that names the file and, where there is one, the object path inside it.

#include <stdexcept>
#include <string>

namespace demlab::store {

/// Stable error codes raised by this module.
namespace codes {
inline constexpr const char* io = "demlab.system.io";         ///< OS or HDF5 I/O failure
inline constexpr const char* format = "demlab.store.format";  ///< file content not as expected
inline constexpr const char* format_version =
    "demlab.store.format_version";  ///< unsupported version
inline constexpr const char* partial_unusable =
    "demlab.store.partial_unusable";  ///< restart payload
inline constexpr const char* checkpoint_corrupt =
    "demlab.store.checkpoint_corrupt";                              ///< torn/corrupt
inline constexpr const char* bad_path = "demlab.store.bad_path";    ///< invalid object path
inline constexpr const char* not_found = "demlab.store.not_found";  ///< object does not exist
inline constexpr const char* bad_slice = "demlab.store.bad_slice";  ///< slice outside the dataset
inline constexpr const char* invalid_argument = "demlab.store.invalid_argument";  ///< API misuse
}  // namespace codes

/// Exception type of demlab::store; `code()` is one of `codes::*`.
class Error : public std::runtime_error {
  public:
    Error(std::string code, const std::string& message)
        : std::runtime_error(message), code_(std::move(code)) {}
    const std::string& code() const { return code_; }

  private:
    std::string code_;
};

/// Thrown by PayloadWriter::reopen when the `.partial` file cannot be used for resuming (missing,
/// unreadable after a crash, or holding fewer rows than the checkpoint recorded). The caller should
/// discard the checkpoint and restart the payload from scratch.
class PartialUnusable : public Error {
  public:
    explicit PartialUnusable(const std::string& message)
        : Error(codes::partial_unusable, message) {}
};

}  // namespace demlab::store
