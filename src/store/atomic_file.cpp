#include "store/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <string>

#include "store/error.hpp"
#include "store/fault_injection.hpp"

namespace demlab::store {
namespace {

[[noreturn]] void throw_errno(const std::string& what, const std::filesystem::path& path, int err) {
    throw Error(codes::io, what + " failed for " + path.string() + ": " + std::strerror(err));
}

// Closes a POSIX descriptor on scope exit.
class Fd {
  public:
    explicit Fd(int fd) : fd_(fd) {}
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
    ~Fd() {
        if (fd_ >= 0) ::close(fd_);
    }
    int get() const { return fd_; }
    /// Closes now and reports the error close(2) gave (NFS reports write errors there).
    int close_checked() {
        const int rc = ::close(fd_);
        fd_ = -1;
        return rc == 0 ? 0 : errno;
    }

  private:
    int fd_;
};

std::filesystem::path parent_dir(const std::filesystem::path& path) {
    const auto parent = path.parent_path();
    return parent.empty() ? std::filesystem::path(".") : parent;
}

}  // namespace

void fsync_file(const std::filesystem::path& path) {
    Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    if (fd.get() < 0) throw_errno("open", path, errno);
    if (::fsync(fd.get()) != 0) throw_errno("fsync", path, errno);
}

void fsync_directory(const std::filesystem::path& dir) {
    Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
    if (fd.get() < 0) throw_errno("open directory", dir, errno);
    if (::fsync(fd.get()) != 0) throw_errno("fsync directory", dir, errno);
}

void create_directories_durably(const std::filesystem::path& dir) {
    const std::filesystem::path leaf = dir.has_filename() ? dir : dir.parent_path();
    std::vector<std::filesystem::path> created;  // whose entries must be made durable
    for (auto p = leaf; !p.empty() && !std::filesystem::exists(p); p = p.parent_path())
        created.push_back(p);
    std::filesystem::create_directories(leaf);
    for (const auto& p : created) fsync_directory(parent_dir(p));
    if (!created.empty()) return;
    // An existing directory may come from an earlier process that did not sync its entry. Its
    // parent is synced where it can be: one that may be entered but not read (a 0711 home) or a
    // file system without directory fsync leaves the entry as durable as it already was, which
    // is no reason to fail a job whose cache lives there.
    try {
        fsync_directory(parent_dir(leaf));
    } catch (const Error&) {
    }
}

void rename_durably(const std::filesystem::path& from, const std::filesystem::path& to) {
    if (::rename(from.c_str(), to.c_str()) != 0) {
        throw_errno("rename to " + to.string(), from, errno);
    }
    fsync_directory(parent_dir(to));
}

namespace {

// Unique within the process (counter) and across processes (pid); O_EXCL refuses collisions.
// remove_stale_temporaries() reads the pid back.
std::filesystem::path temp_path_for(const std::filesystem::path& path) {
    static std::atomic<unsigned> counter{0};
    std::filesystem::path tmp = path;
    tmp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    return tmp;
}

// The writer's pid of a name temp_path_for() made, or 0.
pid_t temp_writer(const std::string& name) {
    const auto at = name.rfind(".tmp.");
    if (at == std::string::npos) return 0;
    const std::string tail = name.substr(at + 5);  // <pid>.<n>
    const auto dot = tail.find('.');
    auto digits = [](const std::string& t) {
        return !t.empty() && t.size() < 12 &&
               t.find_first_not_of("0123456789") == std::string::npos;
    };
    if (dot == std::string::npos || !digits(tail.substr(0, dot)) || !digits(tail.substr(dot + 1)))
        return 0;
    return static_cast<pid_t>(std::stol(tail.substr(0, dot)));
}

void write_all(int fd, const std::byte* data, std::size_t size, const std::filesystem::path& name) {
    std::size_t done = 0;
    while (done < size) {
        const ssize_t n = ::write(fd, data + done, size - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw_errno("write", name, errno);
        }
        done += static_cast<std::size_t>(n);
    }
}

// Writes the temporary through `fill(fd)`, fsyncs and closes it, then renames it over `path`;
// a failure removes the temporary. A kill leaves at most a stray temporary, never a torn `path`.
template <class Fill>
void replace_atomically(const std::filesystem::path& path, Fill&& fill) {
    const std::filesystem::path tmp = temp_path_for(path);
    Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
    if (fd.get() < 0) throw_errno("create", tmp, errno);
    try {
        fill(fd.get(), tmp);
        if (::fsync(fd.get()) != 0) throw_errno("fsync", tmp, errno);
        if (const int err = fd.close_checked(); err != 0) throw_errno("close", tmp, err);
        rename_durably(tmp, path);
    } catch (...) {
        ::unlink(tmp.c_str());
        throw;
    }
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> data) {
    replace_atomically(path, [&](int fd, const std::filesystem::path& tmp) {
        write_all(fd, data.data(), data.size(), tmp);
    });
}

void copy_file_atomically(const std::filesystem::path& from, const std::filesystem::path& to) {
    Fd in(::open(from.c_str(), O_RDONLY | O_CLOEXEC));
    if (in.get() < 0) throw_errno("open", from, errno);
    struct stat st {};
    if (::fstat(in.get(), &st) != 0) throw_errno("stat", from, errno);
    const auto size = static_cast<std::uint64_t>(st.st_size);
    const bool fault = fault::kill_in_copy(to.filename().string());  // the crash tests'
    replace_atomically(to, [&](int fd, const std::filesystem::path& tmp) {
        std::vector<std::byte> buf(1 << 20);
        std::uint64_t copied = 0;
        for (;;) {
            const ssize_t n = ::read(in.get(), buf.data(), buf.size());
            if (n < 0) {
                if (errno == EINTR) continue;
                throw_errno("read", from, errno);
            }
            if (n == 0) break;
            const auto chunk = static_cast<std::size_t>(n);
            if (fault && copied < size / 2 && copied + chunk >= size / 2) {
                write_all(fd, buf.data(), static_cast<std::size_t>(size / 2 - copied), tmp);
                ::raise(SIGKILL);
            }
            write_all(fd, buf.data(), chunk, tmp);
            copied += chunk;
        }
    });
}

std::vector<std::filesystem::path> remove_stale_temporaries(
    const std::filesystem::path& dir, std::filesystem::file_time_type before) {
    std::vector<std::filesystem::path> removed;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
        const pid_t writer = temp_writer(e.path().filename().string());
        if (writer <= 0 || writer == ::getpid()) continue;
        if (::kill(writer, 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to ask
        std::error_code fe;
        const auto written = std::filesystem::last_write_time(e.path(), fe);
        if (fe || written >= before || !e.is_regular_file(fe)) continue;
        if (std::filesystem::remove(e.path(), fe)) removed.push_back(e.path());
    }
    return removed;
}

std::vector<std::byte> read_file(const std::filesystem::path& path) {
    Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    if (fd.get() < 0) throw_errno("open", path, errno);
    std::vector<std::byte> out;
    std::byte buf[65536];
    while (true) {
        const ssize_t n = ::read(fd.get(), buf, sizeof buf);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw_errno("read", path, errno);
        }
        if (n == 0) break;
        out.insert(out.end(), buf, buf + n);
    }
    return out;
}

}  // namespace demlab::store
