// LD_PRELOAD shim for the power-loss test (powercut_test.py): records what each durability call
// of the process makes durable, and what the disk holds at that moment, so that the test can
// rebuild the disk as a power cut would leave it at any point of the run: in the strict POSIX
// model (a file's content is durable only as of its last fsync/fdatasync, a directory's entries
// only as of the directory's last fsync/fdatasync) and in the laxer states a journalling file
// system may leave (the directories as they are, the files as synced; or the directories as
// synced, the files as they are).
//
// With POWERCUT_DIR set, every fsync/fdatasync appends one line to POWERCUT_DIR/log:
//   <seq> <realtime ns> <pid> F|D|E <key> <snapshot id> <size> <tree id> <path>
// (tab-separated; key = "dev:ino:btime ns" of the inode; path for diagnostics only; E: the call
// failed, nothing became durable, only its tree counts), and writes POWERCUT_DIR/s/<snapshot id>:
//   F (regular file): the 4096-byte blocks that differ from the inode's previous snapshot, each as
//     a u64 block index (native byte order) followed by the block's bytes (the last block may be
//     short; its length follows from <size>); content = previous snapshot cut or zero-extended to
//     <size>, then these blocks.
//   D (directory): one line "<key>\t<f|d|l|o>\t<name>" per entry.
// With POWERCUT_ROOT set too (the data directory), each record also walks that tree, at the same
// moment, and writes POWERCUT_DIR/s/<tree id> (omitted, and the previous id given, when nothing
// changed since the previous record's walk):
//   "D\t<key>" opens a directory (the first is POWERCUT_ROOT), then one line per entry,
//   "<key>\t<f|d|l|o>\t<size>\t<content id>\t<name>"; the subdirectories' blocks follow.
//   For a regular file <size> is the length read and <content id>, when not 0, names s/<id>
//   holding the blocks that changed since the inode's previous walk, in the F format (a file
//   not seen by the previous walk: all of its blocks); 0 means unchanged. Other entries: 0 0.
// The walk is what the disk holds just before the call persists anything (every write the
// process made before the call, synced or not): after the previous record returned and before
// this one did, the window that a cut after the previous record stands for.
// The content is read when the call starts (what the call is bound to persist); the sequence
// number and the time are taken after the real call returned, both under one mutex, so that a
// record's time precedes anything the process did after the call, and sequence order is time
// order. syncfs(2) and sync(2) would make everything durable, which the log cannot describe:
// they are recorded as U lines and the test fails on them. Without POWERCUT_DIR the calls pass
// through untouched.
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

enum { block_size = 4096, read_chunk = 1 << 20 };

typedef int (*fd_fn)(int);
typedef int (*syncfs_fn)(int);
typedef void (*sync_fn)(void);

static fd_fn real_fsync, real_fdatasync;
static syncfs_fn real_syncfs;
static sync_fn real_sync;

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static char shadow[4096];
static char tree_root[4096];  // POWERCUT_ROOT, or empty: no walks
static int log_fd = -1;
static uint64_t seq, snap_counter;

// The block hashes of each inode's last snapshot, to write only what changed.
struct inode_state {
    char key[96];
    uint64_t size;
    uint64_t nblocks;
    uint64_t* hashes;
};
static struct inode_state* inodes;
static size_t n_inodes, cap_inodes;

// dlsym's object pointer copied into a function pointer (a cast is not ISO C).
static void lookup(const char* name, void* fn, size_t size) {
    void* p = dlsym(RTLD_NEXT, name);
    if (!p) {
        fprintf(stderr, "powercut_shim: no next %s\n", name);
        abort();
    }
    memcpy(fn, &p, size);
}

static void resolve(void) {
    if (real_fsync) return;
    lookup("fdatasync", &real_fdatasync, sizeof real_fdatasync);
    lookup("syncfs", &real_syncfs, sizeof real_syncfs);
    lookup("sync", &real_sync, sizeof real_sync);
    lookup("fsync", &real_fsync, sizeof real_fsync);
}

__attribute__((constructor)) static void powercut_init(void) {
    resolve();
    const char* dir = getenv("POWERCUT_DIR");
    if (!dir || !*dir || strlen(dir) + 64 > sizeof shadow) return;
    snprintf(shadow, sizeof shadow, "%s", dir);
    const char* root = getenv("POWERCUT_ROOT");
    if (root && strlen(root) < sizeof tree_root) snprintf(tree_root, sizeof tree_root, "%s", root);
    char path[4200];
    snprintf(path, sizeof path, "%s/s", shadow);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/log", shadow);
    log_fd = open(path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd < 0) {
        fprintf(stderr, "powercut_shim: cannot open %s: %s\n", path, strerror(errno));
        abort();
    }
}

static void die(const char* what) {
    fprintf(stderr, "powercut_shim: %s: %s\n", what, strerror(errno));
    abort();
}

static void write_all(int fd, const void* data, size_t size) {
    const char* p = data;
    while (size > 0) {
        ssize_t n = write(fd, p, size);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) die("write");
        p += n;
        size -= (size_t)n;
    }
}

static uint64_t fnv1a(const unsigned char* p, size_t n) {
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

static void key_of(const struct statx* st, char* out, size_t size) {
    const uint64_t dev = ((uint64_t)st->stx_dev_major << 32) | st->stx_dev_minor;
    // Without a birth time a new file that reuses a deleted one's inode number would inherit its
    // content, and an unsynced temporary would look synced: the test would stop seeing the very
    // bugs it is for. Refuse such a file system rather than pass on it.
    if (!(st->stx_mask & STATX_BTIME)) {
        fprintf(stderr,
                "powercut_shim: this file system reports no birth time (statx "
                "STATX_BTIME): reused inode numbers cannot be told apart; run the test "
                "on ext4, xfs or btrfs\n");
        abort();
    }
    const int64_t btime = (int64_t)st->stx_btime.tv_sec * 1000000000 + st->stx_btime.tv_nsec;
    snprintf(out, size, "%" PRIu64 ":%" PRIu64 ":%" PRId64, dev, (uint64_t)st->stx_ino, btime);
}

static struct inode_state* state_for(const char* key) {
    for (size_t i = 0; i < n_inodes; ++i)
        if (strcmp(inodes[i].key, key) == 0) return &inodes[i];
    if (n_inodes == cap_inodes) {
        cap_inodes = cap_inodes ? 2 * cap_inodes : 64;
        inodes = realloc(inodes, cap_inodes * sizeof *inodes);
        if (!inodes) die("realloc");
    }
    struct inode_state* s = &inodes[n_inodes++];
    memset(s, 0, sizeof *s);
    snprintf(s->key, sizeof s->key, "%s", key);
    return s;
}

// Reads up to `size` bytes at `off`, short only at the end of the file.
static size_t read_full(int fd, unsigned char* buf, size_t size, uint64_t off) {
    size_t got = 0;
    while (got < size) {
        const ssize_t n = pread(fd, buf + got, size - got, (off_t)(off + got));
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) die("pread");
        if (n == 0) break;
        got += (size_t)n;
    }
    return got;
}

// Writes the blocks of the regular file open as `fd` that differ from its previous snapshot to
// `out`; returns the file's size.
static uint64_t snapshot_file(int fd, const char* key, int out) {
    int rfd = fd;
    // A descriptor opened write-only cannot be read: read the same inode through /proc.
    if ((fcntl(fd, F_GETFL) & O_ACCMODE) == O_WRONLY) {
        char proc[64];
        snprintf(proc, sizeof proc, "/proc/self/fd/%d", fd);
        rfd = open(proc, O_RDONLY | O_CLOEXEC);
        if (rfd < 0) die("reopen for reading");
    }
    struct inode_state* s = state_for(key);
    static unsigned char buf[read_chunk];
    uint64_t off = 0, nblocks = 0, cap = 0;
    uint64_t* hashes = NULL;
    for (;;) {
        const size_t n = read_full(rfd, buf, sizeof buf, off);
        for (size_t at = 0; at < n; at += block_size) {
            const size_t len = n - at < block_size ? n - at : block_size;
            const uint64_t h = fnv1a(buf + at, len);
            if (nblocks == cap) {
                cap = cap ? 2 * cap : 256;
                hashes = realloc(hashes, cap * sizeof *hashes);
                if (!hashes) die("realloc");
            }
            const uint64_t index = nblocks++;
            hashes[index] = h;
            const uint64_t start = index * block_size;
            const uint64_t prev_len =
                start >= s->size ? 0
                                 : (s->size - start < block_size ? s->size - start : block_size);
            if (index >= s->nblocks || prev_len != len || s->hashes[index] != h) {
                write_all(out, &index, sizeof index);
                write_all(out, buf + at, len);
            }
        }
        off += n;
        if (n < sizeof buf) break;
    }
    if (rfd != fd) close(rfd);
    free(s->hashes);
    s->hashes = hashes;
    s->nblocks = nblocks;
    s->size = off;
    return off;
}

static void snapshot_dir(int fd, int out) {
    const int dfd = openat(fd, ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd < 0) die("open directory");
    DIR* d = fdopendir(dfd);
    if (!d) die("fdopendir");
    struct dirent* e;
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        struct statx st;
        if (statx(dirfd(d), e->d_name, AT_SYMLINK_NOFOLLOW, STATX_TYPE | STATX_INO | STATX_BTIME,
                  &st) != 0)
            continue;  // removed meanwhile
        char key[96], line[4096 + 200];
        key_of(&st, key, sizeof key);
        const char type = S_ISREG(st.stx_mode)   ? 'f'
                          : S_ISDIR(st.stx_mode) ? 'd'
                          : S_ISLNK(st.stx_mode) ? 'l'
                                                 : 'o';
        const int n = snprintf(line, sizeof line, "%s\t%c\t%s\n", key, type, e->d_name);
        write_all(out, line, (size_t)n);
    }
    closedir(d);
}

// --- the walk of the data directory: its namespace and every file's current content ---

// What the previous walk read of each regular file (a copy, so that a change is one memcmp), and
// a descriptor kept open on it: closing a descriptor drops the process's POSIX locks on the file
// (SQLite's), so each file is opened once, and closed only once it has left the tree.
struct seen_file {
    char key[96];
    int fd;
    unsigned char* data;
    size_t size;
    int in_walk;  // seen by the walk under way
};
static struct seen_file* seen;
static size_t n_seen, cap_seen;

struct text {
    char* p;
    size_t n, cap;
};
static struct text tree_now, tree_prev;
static uint64_t tree_prev_id;

static void text_add(struct text* t, const char* s, size_t n) {
    if (t->n + n > t->cap) {
        t->cap = 2 * (t->n + n) + 4096;
        t->p = realloc(t->p, t->cap);
        if (!t->p) die("realloc");
    }
    memcpy(t->p + t->n, s, n);
    t->n += n;
}

static struct seen_file* seen_for(const char* key) {
    for (size_t i = 0; i < n_seen; ++i)
        if (strcmp(seen[i].key, key) == 0) return &seen[i];
    if (n_seen == cap_seen) {
        cap_seen = cap_seen ? 2 * cap_seen : 32;
        seen = realloc(seen, cap_seen * sizeof *seen);
        if (!seen) die("realloc");
    }
    struct seen_file* f = &seen[n_seen++];
    memset(f, 0, sizeof *f);
    f->fd = -1;
    snprintf(f->key, sizeof f->key, "%s", key);
    return f;
}

// Reads the whole file open as `fd` into a fresh buffer; sets *size.
static unsigned char* read_whole(int fd, size_t* size) {
    size_t cap = 1 << 16, n = 0;
    unsigned char* buf = malloc(cap);
    if (!buf) die("malloc");
    for (;;) {
        if (n == cap) {
            cap *= 2;
            buf = realloc(buf, cap);
            if (!buf) die("realloc");
        }
        const size_t got = read_full(fd, buf + n, cap - n, n);
        n += got;
        if (n < cap) break;
    }
    *size = n;
    return buf;
}

// Writes the blocks of `data` (n bytes) that differ from the previous walk's copy in `f` to a new
// snapshot; returns its id, 0 when nothing changed. A file the previous walk did not see (no copy)
// always gets one, even empty: the test may hold older content of that inode.
static uint64_t write_changes(const struct seen_file* f, const unsigned char* data, size_t n) {
    if (f->data && n == f->size && memcmp(data, f->data, n) == 0) return 0;
    char path[4200];
    const uint64_t id = ++snap_counter;
    snprintf(path, sizeof path, "%s/s/%" PRIu64, shadow, id);
    const int out = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out < 0) die("create snapshot");
    for (size_t at = 0; at < n; at += block_size) {
        const size_t len = n - at < block_size ? n - at : block_size;
        const size_t old_len =
            at >= f->size ? 0 : (f->size - at < block_size ? f->size - at : block_size);
        if (old_len != len || memcmp(data + at, f->data + at, len) != 0) {
            const uint64_t index = at / block_size;
            write_all(out, &index, sizeof index);
            write_all(out, data + at, len);
        }
    }
    close(out);
    return id;
}

// The regular file `name` in directory `dfd` as it is now. Sets `key` to its inode's (the one
// opened, should a rename have replaced the one stat saw) and *size to the length read; returns
// the id of the snapshot of what changed since the previous walk (0: nothing), or -1 when it
// is gone (removed or replaced by another kind meanwhile: left out of the tree, as if the walk
// came a moment later). Any other failure aborts: a file silently left out would look lost.
static int64_t walk_file(int dfd, const char* name, char* key, size_t key_size, uint64_t* size) {
    struct seen_file* f = seen_for(key);
    if (f->fd < 0) {
        const int fd = openat(dfd, name, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
        if (fd < 0 && (errno == ENOENT || errno == ELOOP)) return -1;
        if (fd < 0) die("open for the walk");
        struct statx st;
        if (statx(fd, "", AT_EMPTY_PATH, STATX_TYPE | STATX_INO | STATX_BTIME, &st) != 0)
            die("statx");
        if (!S_ISREG(st.stx_mode)) {
            close(fd);
            return -1;
        }
        key_of(&st, key, key_size);
        f = seen_for(key);  // the same entry unless a rename raced the walk
        if (f->fd >= 0)
            close(fd);  // already open: only a raced rename brings this here
        else
            f->fd = fd;
    }
    f->in_walk = 1;
    size_t n;
    unsigned char* data = read_whole(f->fd, &n);
    const uint64_t id = write_changes(f, data, n);
    free(f->data);
    f->data = data;
    f->size = n;
    *size = n;
    return (int64_t)id;
}

static void walk_dir(int dfd, int depth) {
    if (depth > 16) return;  // a loop: the test finds the tree truncated
    struct statx st;
    char key[96], line[4096 + 300];
    if (statx(dfd, "", AT_EMPTY_PATH, STATX_TYPE | STATX_INO | STATX_BTIME, &st) != 0) die("statx");
    key_of(&st, key, sizeof key);
    text_add(&tree_now, line, (size_t)snprintf(line, sizeof line, "D\t%s\n", key));
    const int lfd = openat(dfd, ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (lfd < 0) die("open directory for the walk");
    DIR* d = fdopendir(lfd);
    if (!d) die("fdopendir");
    char(*subdirs)[256] = NULL;
    size_t n_sub = 0;
    struct dirent* e;
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        if (statx(dirfd(d), e->d_name, AT_SYMLINK_NOFOLLOW,
                  STATX_TYPE | STATX_INO | STATX_BTIME | STATX_SIZE, &st) != 0)
            continue;  // removed meanwhile
        key_of(&st, key, sizeof key);
        uint64_t size = 0;
        int64_t id = 0;
        char type = 'o';
        if (S_ISREG(st.stx_mode)) {
            type = 'f';
            id = walk_file(dirfd(d), e->d_name, key, sizeof key, &size);
            if (id < 0) continue;
        } else if (S_ISDIR(st.stx_mode)) {
            type = 'd';
            subdirs = realloc(subdirs, (n_sub + 1) * sizeof *subdirs);
            if (!subdirs) die("realloc");
            snprintf(subdirs[n_sub++], sizeof *subdirs, "%s", e->d_name);
        } else if (S_ISLNK(st.stx_mode)) {
            type = 'l';
        }
        text_add(&tree_now, line,
                 (size_t)snprintf(line, sizeof line, "%s\t%c\t%" PRIu64 "\t%" PRId64 "\t%s\n", key,
                                  type, size, id, e->d_name));
    }
    // The subdirectories after this directory's lines: each block is one directory's listing.
    for (size_t i = 0; i < n_sub; ++i) {
        const int sub = openat(dirfd(d), subdirs[i], O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (sub < 0 && (errno == ENOENT || errno == ENOTDIR)) continue;  // gone meanwhile
        if (sub < 0) die("open directory for the walk");
        walk_dir(sub, depth + 1);
        close(sub);
    }
    free(subdirs);
    closedir(d);
}

// Walks POWERCUT_ROOT; returns the id of the tree file (the previous one if nothing changed),
// 0 without POWERCUT_ROOT or when it cannot be opened.
static uint64_t walk_tree(void) {
    if (!tree_root[0]) return 0;
    const int rfd = open(tree_root, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (rfd < 0) return 0;
    tree_now.n = 0;
    for (size_t i = 0; i < n_seen; ++i) seen[i].in_walk = 0;
    walk_dir(rfd, 0);
    close(rfd);
    // Files that left the tree: the test keeps their last content; a return reads them whole.
    for (size_t i = n_seen; i-- > 0;) {
        if (seen[i].in_walk) continue;
        if (seen[i].fd >= 0) close(seen[i].fd);
        free(seen[i].data);
        seen[i] = seen[--n_seen];
    }
    if (tree_prev_id && tree_now.n == tree_prev.n &&
        memcmp(tree_now.p, tree_prev.p, tree_now.n) == 0)
        return tree_prev_id;
    char path[4200];
    const uint64_t id = ++snap_counter;
    snprintf(path, sizeof path, "%s/s/%" PRIu64, shadow, id);
    const int out = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out < 0) die("create tree");
    write_all(out, tree_now.p, tree_now.n);
    close(out);
    const struct text t = tree_prev;
    tree_prev = tree_now;
    tree_now = t;
    tree_prev_id = id;
    return id;
}

static void record_line(const char* kind, const char* key, uint64_t snap, uint64_t size,
                        uint64_t tree, int fd) {
    char path[4096] = "?", proc[64], line[4096 + 300];
    if (fd >= 0) {
        snprintf(proc, sizeof proc, "/proc/self/fd/%d", fd);
        const ssize_t n = readlink(proc, path, sizeof path - 1);
        path[n > 0 ? n : 1] = '\0';
    }
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    const int64_t ns = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
    const int n = snprintf(line, sizeof line,
                           "%" PRIu64 "\t%" PRId64 "\t%d\t%s\t%s\t%" PRIu64 "\t%" PRIu64
                           "\t%" PRIu64 "\t%s\n",
                           ++seq, ns, (int)getpid(), kind, key, snap, size, tree, path);
    write_all(log_fd, line, (size_t)n);
}

static int durable(int fd, fd_fn real) {
    resolve();
    if (log_fd < 0) return real(fd);
    struct statx st;
    if (statx(fd, "", AT_EMPTY_PATH, STATX_TYPE | STATX_INO | STATX_BTIME, &st) != 0 ||
        !(S_ISREG(st.stx_mode) || S_ISDIR(st.stx_mode)))
        return real(fd);
    char key[96], path[4200];
    key_of(&st, key, sizeof key);
    const int saved = errno;
    pthread_mutex_lock(&mu);
    const uint64_t snap = ++snap_counter;
    snprintf(path, sizeof path, "%s/s/%" PRIu64, shadow, snap);
    const int out = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out < 0) die("create snapshot");
    uint64_t size = 0;
    if (S_ISREG(st.stx_mode))
        size = snapshot_file(fd, key, out);
    else
        snapshot_dir(fd, out);
    close(out);
    // The disk as it is before the call persists anything: what a cut just before this record
    // returns may leave beyond the durable state, under the laxer models.
    const uint64_t tree = walk_tree();
    // The lock is held through the real call: the records are then in the order of their
    // snapshots, and a cut after record k holds exactly the snapshots up to k. Released between
    // them, two threads syncing one directory could record in the other order, and the rebuild
    // would keep the older listing (a payload "lost" that the daemon had made durable). The
    // daemon's fsyncs are serialised only under this test.
    errno = saved;
    const int rc = real(fd);
    if (rc != 0) {
        // Nothing became durable: the next snapshot of the file must not build on this one. The
        // record stays (as E), for its walk: the next one's changes build on it.
        const int err = errno;
        if (S_ISREG(st.stx_mode)) {
            struct inode_state* s = state_for(key);
            free(s->hashes);
            s->hashes = NULL;
            s->nblocks = s->size = 0;
        }
        record_line("E", key, 0, 0, tree, fd);
        pthread_mutex_unlock(&mu);
        errno = err;
        return rc;
    }
    record_line(S_ISREG(st.stx_mode) ? "F" : "D", key, snap, size, tree, fd);
    pthread_mutex_unlock(&mu);
    return 0;
}

int fsync(int fd) {
    resolve();
    return durable(fd, real_fsync);
}

int fdatasync(int fd) {
    resolve();
    return durable(fd, real_fdatasync);
}

int syncfs(int fd) {
    resolve();
    if (log_fd >= 0) {
        pthread_mutex_lock(&mu);
        record_line("U", "syncfs", 0, 0, 0, fd);
        pthread_mutex_unlock(&mu);
    }
    return real_syncfs(fd);
}

void sync(void) {
    resolve();
    if (log_fd >= 0) {
        pthread_mutex_lock(&mu);
        record_line("U", "sync", 0, 0, 0, -1);
        pthread_mutex_unlock(&mu);
    }
    real_sync();
}
