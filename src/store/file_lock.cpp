#include "store/file_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <thread>

#include "store/error.hpp"

namespace demlab::store {
namespace {

[[noreturn]] void fail(const std::string& what, const std::filesystem::path& path, int err) {
    throw Error(codes::io, what + " failed for " + path.string() + ": " + std::strerror(err));
}

// The descriptor's file is still the one `path` names: a holder that removed it before letting
// go leaves its waiters holding a lock on a file nobody else can open.
bool still_named(int fd, const std::filesystem::path& path) {
    struct stat held {
    }, named{};
    if (::fstat(fd, &held) != 0) return false;
    if (::stat(path.c_str(), &named) != 0) return false;
    return held.st_dev == named.st_dev && held.st_ino == named.st_ino;
}

int open_lock_file(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) fail("open lock file", path, errno);
    return fd;
}

// LOCK_NB: true when locked, false when another holds it.
bool lock_now(int fd, const std::filesystem::path& path) {
    for (;;) {
        if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return true;
        if (errno == EWOULDBLOCK) return false;
        if (errno != EINTR) {
            const int err = errno;
            ::close(fd);
            fail("flock", path, err);
        }
    }
}

}  // namespace

FileLock FileLock::acquire(const std::filesystem::path& path, const std::function<void()>& waiting,
                           std::chrono::milliseconds poll) {
    for (;;) {
        const int fd = open_lock_file(path);
        try {
            while (!lock_now(fd, path)) {
                if (waiting) waiting();
                std::this_thread::sleep_for(poll);
            }
        } catch (...) {
            ::close(fd);
            throw;
        }
        if (still_named(fd, path)) return FileLock(path, fd);
        ::close(fd);  // won the lock on a removed file: its holder finished
    }
}

std::optional<FileLock> FileLock::try_acquire(const std::filesystem::path& path) {
    for (;;) {
        const int fd = open_lock_file(path);
        if (!lock_now(fd, path)) {
            ::close(fd);
            return std::nullopt;
        }
        if (still_named(fd, path)) return FileLock(path, fd);
        ::close(fd);
    }
}

FileLock::FileLock(FileLock&& other) noexcept : path_(std::move(other.path_)), fd_(other.fd_) {
    other.fd_ = -1;
}

FileLock& FileLock::operator=(FileLock&& other) noexcept {
    if (this != &other) {
        release();
        path_ = std::move(other.path_);
        fd_ = other.fd_;
        other.fd_ = -1;
    }
    return *this;
}

FileLock::~FileLock() { release(); }

void FileLock::release() noexcept {
    if (fd_ < 0) return;
    ::unlink(path_.c_str());  // while still held: no one can win a lock on this file meanwhile
    ::close(fd_);
    fd_ = -1;
}

}  // namespace demlab::store
