#include "store/journal_driver.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "store/atomic_file.hpp"
#include "store/checkpoint_file.hpp"
#include "store/error.hpp"
#include "store/fault_injection.hpp"

namespace demlab::store::detail {
namespace {

constexpr char kMagic[8] = {'D', 'M', 'L', 'B', 'J', 'R', 'N', 'L'};
constexpr std::uint32_t kJournalVersion = 1;
// The largest address an off_t reaches, as sec2 has it.
constexpr haddr_t kMaxAddr = (haddr_t{1} << (8 * sizeof(off_t) - 1)) - 1;

struct Pending {
    haddr_t addr;
    std::vector<unsigned char> bytes;
};

struct Impl;

// What get_handle hands out: a POSIX descriptor first (H5FD_FEAT_POSIX_COMPAT_HANDLE, used for
// fsync by the module), then the way back to the file's state for commit_journal().
struct Handle {
    int fd = -1;
    Impl* impl = nullptr;
};

struct Impl {
    Handle handle;
    std::string name;
    bool writable = false;
    dev_t device = 0;
    ino_t inode = 0;
    haddr_t eoa = 0;
    haddr_t eof = 0;        // the end of file HDF5 sees (sec2's eof)
    haddr_t committed = 0;  // bytes below this are the last commit's: writes there wait
    haddr_t physical = 0;   // size of the file on disk
    bool write_failed = false;
    std::vector<Pending> pending;  // in write order: a later entry wins where two overlap
};

// HDF5 sees this; its public part must come first.
struct File {
    H5FD_t pub;
    Impl* impl;
};

Impl& impl_of(const H5FD_t* f) { return *reinterpret_cast<const File*>(f)->impl; }

herr_t fail(const char* func, H5E_minor_t minor, const std::string& message) {
    H5Epush2(H5E_DEFAULT, __FILE__, func, __LINE__, H5E_ERR_CLS, H5E_VFL, minor, "%s",
             message.c_str());
    return -1;
}

std::string errno_text(const std::string& what, const std::string& name) {
    return what + " " + name + ": " + std::strerror(errno);
}

bool pwrite_all(int fd, const unsigned char* data, std::size_t size, haddr_t addr) {
    while (size > 0) {
        const ssize_t n = ::pwrite(fd, data, size, static_cast<off_t>(addr));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        data += n;
        size -= static_cast<std::size_t>(n);
        addr += static_cast<haddr_t>(n);
    }
    return true;
}

// --- the journal: magic, version, end of file, count, then (addr, size, bytes) per write, CRC ---

struct Journal {
    haddr_t eof = 0;
    std::vector<Pending> writes;
};

void put_u64(std::vector<std::byte>& out, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::byte>((v >> (8 * i)) & 0xFFu));
}

std::uint64_t get_u64(const std::vector<std::byte>& in, std::size_t pos) {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::to_integer<std::uint64_t>(in[pos + i]) << (8 * i);
    return v;
}

std::vector<std::byte> encode(const Journal& j) {
    std::size_t size = 8 + 4 + 8 + 8 + 4;
    for (const auto& w : j.writes) size += 16 + w.bytes.size();
    std::vector<std::byte> out;
    out.reserve(size);
    for (char c : kMagic) out.push_back(static_cast<std::byte>(c));
    for (int i = 0; i < 4; ++i)
        out.push_back(static_cast<std::byte>((kJournalVersion >> (8 * i)) & 0xFFu));
    put_u64(out, j.eof);
    put_u64(out, j.writes.size());
    for (const auto& w : j.writes) {
        put_u64(out, w.addr);
        put_u64(out, w.bytes.size());
        const auto* b = reinterpret_cast<const std::byte*>(w.bytes.data());
        out.insert(out.end(), b, b + w.bytes.size());
    }
    const std::uint32_t crc = crc32(out.data(), out.size());
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::byte>((crc >> (8 * i)) & 0xFFu));
    return out;
}

// Empty when the bytes are not one whole journal (torn while being written).
std::optional<Journal> decode(const std::vector<std::byte>& in) {
    if (in.size() < 32 || std::memcmp(in.data(), kMagic, 8) != 0) return std::nullopt;
    std::uint32_t stored = 0, version = 0;
    for (int i = 0; i < 4; ++i) {
        stored |= std::to_integer<std::uint32_t>(in[in.size() - 4 + i]) << (8 * i);
        version |= std::to_integer<std::uint32_t>(in[8 + i]) << (8 * i);
    }
    if (version != kJournalVersion || crc32(in.data(), in.size() - 4) != stored)
        return std::nullopt;
    Journal j;
    j.eof = get_u64(in, 12);
    const std::uint64_t count = get_u64(in, 20);
    std::size_t pos = 28;
    const std::size_t end = in.size() - 4;
    for (std::uint64_t k = 0; k < count; ++k) {
        if (end - pos < 16) return std::nullopt;
        Pending w;
        w.addr = get_u64(in, pos);
        const std::uint64_t size = get_u64(in, pos + 8);
        pos += 16;
        if (end - pos < size) return std::nullopt;
        const auto* b = reinterpret_cast<const unsigned char*>(in.data() + pos);
        w.bytes.assign(b, b + size);
        pos += size;
        j.writes.push_back(std::move(w));
    }
    if (pos != end) return std::nullopt;
    return j;
}

std::filesystem::path directory_of(const std::filesystem::path& p) {
    const auto dir = p.parent_path();
    return dir.empty() ? std::filesystem::path(".") : dir;
}

// Writes, truncates and fsyncs: the file becomes the journal's state. Idempotent.
void apply(int fd, const Journal& j, const std::string& name, int kill_after) {
    int applied = 0;
    for (const auto& w : j.writes) {
        if (kill_after >= 0 && applied == kill_after) ::raise(SIGKILL);
        if (!pwrite_all(fd, w.bytes.data(), w.bytes.size(), w.addr))
            throw Error(codes::io, errno_text("cannot write the journal's pages into", name));
        ++applied;
    }
    if (::ftruncate(fd, static_cast<off_t>(j.eof)) != 0)
        throw Error(codes::io, errno_text("cannot set the size of", name));
    if (::fsync(fd) != 0) throw Error(codes::io, errno_text("fsync failed for", name));
}

// Written in place, not renamed: a torn journal fails its CRC and is discarded, and a kill leaves
// no temporary file behind. Complete and durable (file and directory entry) on return.
void write_journal(const std::filesystem::path& path, const std::vector<std::byte>& data) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw Error(codes::io, errno_text("cannot create", path.string()));
    const bool ok =
        pwrite_all(fd, reinterpret_cast<const unsigned char*>(data.data()), data.size(), 0) &&
        ::fsync(fd) == 0;
    const int err = errno;
    ::close(fd);
    errno = err;
    if (!ok) throw Error(codes::io, errno_text("cannot write", path.string()));
    fsync_directory(directory_of(path));
}

void commit(Impl& f) {
    if (!f.writable) return;
    if (f.write_failed) {
        f.pending.clear();
        f.write_failed = false;
        throw Error(codes::io, "a write to " + f.name +
                                   " failed since its last commit: it stays at that commit");
    }
    // The bytes past the committed end first: the journal's state refers to them.
    if (::fsync(f.handle.fd) != 0) throw Error(codes::io, errno_text("fsync failed for", f.name));
    if (f.pending.empty() && f.physical == f.eof) {
        f.committed = f.eof;
        return;
    }
    Journal j;
    j.eof = f.eof;
    j.writes = std::move(f.pending);
    f.pending.clear();
    // The crash tests' kill point (store/fault_injection.hpp); -2 when none is armed.
    const int kill_after = fault::kill_point_in_commit(j.writes.size());
    if (kill_after == -1) ::raise(SIGKILL);
    const auto journal = journal_path_for(f.name);
    write_journal(journal, encode(j));  // the commit point
    apply(f.handle.fd, j, f.name, kill_after);
    if (::unlink(journal.c_str()) != 0)
        throw Error(codes::io, errno_text("cannot remove", journal.string()));
    // Else a power loss could bring the journal back over a later commit.
    fsync_directory(directory_of(journal));
    f.physical = f.committed = f.eof;
}

// --- the driver's callbacks (sec2's behaviour where nothing waits) ---

H5FD_t* drv_open(const char* name, unsigned flags, hid_t, haddr_t maxaddr) {
    if (name == nullptr || *name == '\0' || maxaddr == 0 || maxaddr == HADDR_UNDEF) {
        fail("open", H5E_BADVALUE, "invalid file name or maxaddr");
        return nullptr;
    }
    int o_flags = (flags & H5F_ACC_RDWR) ? O_RDWR : O_RDONLY;
    if (flags & H5F_ACC_TRUNC) o_flags |= O_TRUNC;
    if (flags & H5F_ACC_CREAT) o_flags |= O_CREAT;
    if (flags & H5F_ACC_EXCL) o_flags |= O_EXCL;
    const int fd = ::open(name, o_flags | O_CLOEXEC, 0666);
    if (fd < 0) {
        fail("open", H5E_CANTOPENFILE, errno_text("unable to open", name));
        return nullptr;
    }
    struct stat sb {};
    if (::fstat(fd, &sb) != 0) {
        fail("open", H5E_BADFILE, errno_text("unable to fstat", name));
        ::close(fd);
        return nullptr;
    }
    auto* impl = new Impl;
    impl->handle = {fd, impl};
    impl->name = name;
    impl->writable = (flags & H5F_ACC_RDWR) != 0;
    impl->device = sb.st_dev;
    impl->inode = sb.st_ino;
    impl->eof = impl->committed = impl->physical = static_cast<haddr_t>(sb.st_size);
    auto* file = new File{};
    file->impl = impl;
    return &file->pub;
}

herr_t drv_close(H5FD_t* f) {
    File* file = reinterpret_cast<File*>(f);
    Impl* impl = file->impl;
    herr_t rc = 0;
    try {
        commit(*impl);
    } catch (const Error& e) {
        rc = fail("close", H5E_CANTCLOSEFILE, e.what());
    }
    if (::close(impl->handle.fd) != 0 && rc == 0)
        rc = fail("close", H5E_CANTCLOSEFILE, errno_text("unable to close", impl->name));
    delete impl;
    delete file;
    return rc;
}

int drv_cmp(const H5FD_t* a, const H5FD_t* b) {
    const Impl& x = impl_of(a);
    const Impl& y = impl_of(b);
    if (x.device != y.device) return x.device < y.device ? -1 : 1;
    if (x.inode != y.inode) return x.inode < y.inode ? -1 : 1;
    return 0;
}

herr_t drv_query(const H5FD_t*, unsigned long* flags) {
    if (flags) {
        *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA |
                 H5FD_FEAT_DATA_SIEVE | H5FD_FEAT_AGGREGATE_SMALLDATA |
                 H5FD_FEAT_POSIX_COMPAT_HANDLE | H5FD_FEAT_DEFAULT_VFD_COMPATIBLE;
    }
    return 0;
}

haddr_t drv_get_eoa(const H5FD_t* f, H5FD_mem_t) { return impl_of(f).eoa; }

herr_t drv_set_eoa(H5FD_t* f, H5FD_mem_t, haddr_t addr) {
    impl_of(f).eoa = addr;
    return 0;
}

haddr_t drv_get_eof(const H5FD_t* f, H5FD_mem_t) { return impl_of(f).eof; }

herr_t drv_get_handle(H5FD_t* f, hid_t, void** handle) {
    if (handle == nullptr) return fail("get_handle", H5E_BADVALUE, "file handle not valid");
    *handle = &impl_of(f).handle;
    return 0;
}

herr_t drv_read(H5FD_t* f, H5FD_mem_t, hid_t, haddr_t addr, size_t size, void* buf) {
    Impl& impl = impl_of(f);
    auto* out = static_cast<unsigned char*>(buf);
    std::size_t done = 0;
    while (done < size) {
        const ssize_t n =
            ::pread(impl.handle.fd, out + done, size - done, static_cast<off_t>(addr + done));
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return fail("read", H5E_READERROR, errno_text("file read failed", impl.name));
        if (n == 0) {  // end of file, not of the address space
            std::memset(out + done, 0, size - done);
            break;
        }
        done += static_cast<std::size_t>(n);
    }
    for (const auto& p : impl.pending) {  // what waits is what the file holds for HDF5
        const haddr_t lo = std::max(addr, p.addr);
        const haddr_t hi = std::min(addr + size, p.addr + p.bytes.size());
        if (lo < hi) std::memcpy(out + (lo - addr), p.bytes.data() + (lo - p.addr), hi - lo);
    }
    return 0;
}

herr_t drv_write(H5FD_t* f, H5FD_mem_t, hid_t, haddr_t addr, size_t size, const void* buf) {
    Impl& impl = impl_of(f);
    const auto* in = static_cast<const unsigned char*>(buf);
    // The part onto committed bytes waits; the part past them is written now.
    const std::size_t held =
        addr < impl.committed
            ? static_cast<std::size_t>(std::min<haddr_t>(size, impl.committed - addr))
            : 0;
    if (held > 0) impl.pending.push_back({addr, std::vector<unsigned char>(in, in + held)});
    if (held < size) {
        if (!pwrite_all(impl.handle.fd, in + held, size - held, addr + held)) {
            impl.write_failed = true;
            return fail("write", H5E_WRITEERROR, errno_text("file write failed", impl.name));
        }
        impl.physical = std::max<haddr_t>(impl.physical, addr + size);
    }
    impl.eof = std::max<haddr_t>(impl.eof, addr + size);
    return 0;
}

herr_t drv_truncate(H5FD_t* f, hid_t, hbool_t) {
    Impl& impl = impl_of(f);
    if (impl.eoa == impl.eof) return 0;
    // Cutting into committed bytes waits for the commit, like the writes there.
    if (impl.eoa >= impl.committed) {
        if (::ftruncate(impl.handle.fd, static_cast<off_t>(impl.eoa)) != 0) {
            impl.write_failed = true;
            return fail("truncate", H5E_SEEKERROR, errno_text("unable to truncate", impl.name));
        }
        impl.physical = impl.eoa;
    }
    impl.eof = impl.eoa;
    return 0;
}

herr_t drv_lock(H5FD_t* f, hbool_t rw) {
    Impl& impl = impl_of(f);
    if (::flock(impl.handle.fd, (rw ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0 && errno != ENOSYS)
        return fail("lock", H5E_BADFILE, errno_text("unable to lock", impl.name));
    return 0;
}

herr_t drv_unlock(H5FD_t* f) {
    Impl& impl = impl_of(f);
    if (::flock(impl.handle.fd, LOCK_UN) != 0 && errno != ENOSYS)
        return fail("unlock", H5E_BADFILE, errno_text("unable to unlock", impl.name));
    return 0;
}

H5FD_class_t make_class() {
    H5FD_class_t c{};
    c.name = "demlab_journal";
    c.maxaddr = kMaxAddr;
    c.fc_degree = H5F_CLOSE_WEAK;
    c.open = drv_open;
    c.close = drv_close;
    c.cmp = drv_cmp;
    c.query = drv_query;
    c.get_eoa = drv_get_eoa;
    c.set_eoa = drv_set_eoa;
    c.get_eof = drv_get_eof;
    c.get_handle = drv_get_handle;
    c.read = drv_read;
    c.write = drv_write;
    c.truncate = drv_truncate;
    c.lock = drv_lock;
    c.unlock = drv_unlock;
    const H5FD_mem_t map[H5FD_MEM_NTYPES] = H5FD_FLMAP_DICHOTOMY;
    std::copy(std::begin(map), std::end(map), std::begin(c.fl_map));
    return c;
}

hid_t driver_id(const Hdf5Context& ctx) {
    static const H5FD_class_t cls = make_class();
    static hid_t id = H5I_INVALID_HID;
    if (id < 0 || H5Iis_valid(id) <= 0) id = check_id(H5FDregister(&cls), "H5FDregister", ctx);
    return id;
}

}  // namespace

void set_journal_driver(hid_t fapl, const Hdf5Context& ctx) {
    check_status(H5Pset_driver(fapl, driver_id(ctx), nullptr), "H5Pset_driver", ctx);
}

void commit_journal(hid_t file, const Hdf5Context& ctx) {
    void* handle = nullptr;
    check_status(H5Fget_vfd_handle(file, H5P_DEFAULT, &handle), "H5Fget_vfd_handle", ctx);
    commit(*static_cast<Handle*>(handle)->impl);
}

std::filesystem::path journal_path_for(const std::filesystem::path& file) {
    std::filesystem::path p = file;
    p += ".journal";
    return p;
}

bool recover_journal(const std::filesystem::path& file) {
    const auto journal = journal_path_for(file);
    std::error_code ec;
    if (!std::filesystem::exists(journal, ec)) return false;
    const std::optional<Journal> j = decode(read_file(journal));
    if (j) {
        const int fd = ::open(file.c_str(), O_RDWR | O_CLOEXEC);
        if (fd < 0) throw Error(codes::io, errno_text("cannot open", file.string()));
        try {
            apply(fd, *j, file.string(), -1);
        } catch (...) {
            ::close(fd);
            throw;
        }
        ::close(fd);
    }
    if (::unlink(journal.c_str()) != 0)
        throw Error(codes::io, errno_text("cannot remove", journal.string()));
    fsync_directory(directory_of(journal));
    return j.has_value();
}

}  // namespace demlab::store::detail
