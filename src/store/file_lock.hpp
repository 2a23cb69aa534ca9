#pragma once
// An exclusive lock on a lock file (flock(2)) that leaves no file behind: the holder removes the
// file before it lets go, and a waiter that then wins the lock on the removed file sees that its
// path names another file (or none) and tries again. flock locks belong to the open file, so two
// threads of one process exclude each other as two processes do, and a killed holder's lock is
// released by the kernel (its file stays, and the next holder removes it).

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>

namespace demlab::store {

class FileLock {
  public:
    /// Waits for the lock on `path` (its directory must exist), calling `waiting()` every `poll`
    /// while another holds it; whatever `waiting` throws (a cancel) abandons the wait. Throws
    /// Error(codes::io) when the file cannot be opened or locked.
    static FileLock acquire(const std::filesystem::path& path, const std::function<void()>& waiting,
                            std::chrono::milliseconds poll = std::chrono::milliseconds(50));
    /// The lock when nobody holds it, else nullopt (never waits).
    static std::optional<FileLock> try_acquire(const std::filesystem::path& path);

    FileLock(FileLock&& other) noexcept;
    FileLock& operator=(FileLock&& other) noexcept;
    FileLock(const FileLock&) = delete;
    FileLock& operator=(const FileLock&) = delete;
    /// Removes the lock file, then unlocks.
    ~FileLock();

  private:
    FileLock(std::filesystem::path path, int fd) : path_(std::move(path)), fd_(fd) {}
    void release() noexcept;
    std::filesystem::path path_;
    int fd_ = -1;
};

}  // namespace demlab::store
