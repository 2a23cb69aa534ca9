#!/usr/bin/python3
"""Power-loss test of demlabd: no acknowledged job is lost, no result is torn, at any cut.

    powercut_test.py --demlabd PATH --shim PATH [--cuts N] [--only fake|real]
                     [--model NAME]... [--keep]

powercut_shim.c, preloaded into demlabd, records each fsync/fdatasync (a sequence number, the
time it returned, the file's content or the directory's listing) and, at the same moment, the
data directory as it is (every listing, every file's size and content, synced or not). After a
run that ends in kill -9, the disk as a cut after record k would leave it is rebuilt for every
k (past --cuts records, for --cuts spread ones and those on both sides of each 202), in five
models. A cut after record k stands for a power loss at any moment before record k+1 returned;
"as it is at the cut" is the disk just before record k+1 persisted anything (after the last
record: the disk the kill left).
  - strict (POSIX, ALICE/CrashMonkey style): a file holds exactly what its last completed
    fsync/fdatasync made durable, a directory exactly the entries of its last one; nothing else
    survives. From the data directory as it was before the daemon started (empty), each
    directory gets its latest listing <= k (never synced: empty, as it was created after the
    start), each file name the content of its inode's latest snapshot <= k (none: empty).
  - namespace (ext4 data=ordered with delayed allocation): every directory as it is at the cut
    (the journal commits each create, rename and unlink with any later fsync, of any file), each
    file as synced, cut to the smallest size it had since (a truncation is journalled too), its
    unsynced blocks absent: a file never synced since it was created is empty, the
    zero-length-file-after-rename of a replace without fsync.
  - namespace-zeros: as namespace, but each file of its size at the cut, zero-filled past what
    was synced (the size durable before the data: XFS, ext4 data=writeback).
  - unsynced: directories as synced, files as they are at the cut (writeback got there first):
    nothing may trust an unsynced file to be absent or short.
  - unsynced-torn: directories as synced, and of each file's blocks written since its last
    fsync only some on the disk: the old or the new one of each block rewritten in place, a
    prefix of the appended ones (a pseudo-random choice fixed by the two contents). Nothing may
    trust an unsynced file to be either absent or complete: this is the state a journal (the
    payload's, SQLite's) exists for.
Every model is checked at every cut, once per distinct state (a cut that changes nothing the
checks read is not checked twice):
  - PRAGMA integrity_check of the catalog is ok;
  - every job acknowledged (202) before record k+1 is in the catalog;
  - every job the catalog says succeeded has its payload, of the recorded size and SHA-256.
And on some cuts demlabd, without the shim, is started on the rebuilt directory: it must
start, and every job in the catalog must reach succeeded (or failed with a user error, never
one of the recovery) with a payload whose download matches its SHA-256; a job that holds a
checkpoint and its partial payload at the cut must resume from them (summary "resumed"), as a
power loss at any moment, inside a payload commit included, resumes from the last checkpoint
written (docs/operations.md). Strict recovers the last cut and cuts spread over the run; the
other models the last cut and the few cuts whose job files they change the most (Recoveries).

Two runs: fake-runner jobs (a stream of submissions, some finished, killed mid-stream), and two
small real jobs (HDF5 payloads through the journalled driver, checkpoints), killed mid-job.
Exit 0 and "powercut ok" on success; "FAILED: ..." and exit 1 on the first violation.

Limits of the models: each is one state per cut, not every state a file system may leave (the
torn one is one pseudo-random mix of blocks per pair of contents, not all of them; no model
mixes a durable rename with some of its directory's other changes but not all); blocks are 4 KiB,
so a torn sector inside a block is not modelled; a file truncated and rewritten between two
walks keeps its old bytes up to its new size under the namespace models (ext4 would show it
empty or new); "at the cut" is a walk made under the shim's lock while other threads may write,
so a file changing during the walk is read part old, part new, a state the torn model covers
anyway; writes through O_SYNC/O_DSYNC descriptors, msync and sync_file_range are not modelled
(demlabd uses none of them: strace of both runners); an inode is known by device, number and
birth time, so a reused inode number is told apart only where statx gives a birth time.
"""
import argparse
import ctypes
import hashlib
import heapq
import itertools
import json
import os
import random
import shutil
import signal
import sqlite3
import struct
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

started = []  # (name, pid) of the daemons to stop at exit


class Failure(Exception):
    pass


def check(cond, *what):
    if not cond:
        raise Failure(" ".join(str(w) for w in what))


def log(*what):
    print("powercut:", *what, flush=True)


def wait_for(what, fn, timeout):
    end = time.monotonic() + timeout
    while True:
        v = fn()
        if v:
            return v
        if time.monotonic() > end:
            raise Failure(f"timed out waiting for {what}")
        time.sleep(0.02)


def fake_spec(seed):
    """A small valid Series III experiment; the fake runner does not run it."""
    return {"schema_version": 1, "series": "III", "seed": seed,
            "assembly": {"generate": {"particles": 64}},
            "loading": {"gamma_max": 0.002, "n": 8, "phi": 0.0,
                        "rate": {"inertial_number": 0.001}},
            "outputs": {"profile_interval": 0.001, "timeseries_interval": 0.0005, "slices": 8}}


def real_spec(seed, gamma_max, checkpoint_interval):
    """A 32-disk Series III experiment: a second or so of real work."""
    return {"schema_version": 1, "series": "III", "seed": seed,
            "assembly": {"generate": {"particles": 32, "aspect": 1.0, "max_unbalanced": 0.01}},
            "loading": {"gamma_max": gamma_max, "n": 2, "phi": 0.0,
                        "rate": {"inertial_number": 1e-3}},
            "numerics": {"checkpoint_interval": checkpoint_interval},
            "outputs": {"profile_interval": 0.001, "timeseries_interval": 0.0005, "slices": 4}}


class Daemon:
    def __init__(self, binary, data, args, env, name):
        self.data, self.name = data, name
        portf = os.path.join(data, "demlabd.port")
        if os.path.exists(portf):
            os.remove(portf)
        self.logf = open(os.path.join(os.path.dirname(data), f"{name}.log"), "ab")
        self.p = subprocess.Popen([binary, "--data", data, "--port", "0", "--log-format", "json"]
                                  + args, env=env, stdout=self.logf, stderr=subprocess.STDOUT)
        started.append((name, self.p.pid))

        def port():
            if self.p.poll() is not None:
                self.logf.flush()
                tail = open(self.logf.name, errors="replace").readlines()[-8:]
                raise Failure(f"{name} exited {self.p.returncode} at start: {''.join(tail)}")
            try:
                return int(open(portf).read().strip() or 0)
            except (OSError, ValueError):
                return 0

        self.port = wait_for(f"{name} to listen", port, 60)

    def stop(self, sig):
        self.p.send_signal(sig)
        rc = self.p.wait(timeout=60)
        started.remove((self.name, self.p.pid))
        self.logf.close()
        return rc

    def http(self, method, path, body=None, raw=False):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(f"http://127.0.0.1:{self.port}{path}", data=data,
                                     method=method, headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                got = r.read()
                return r.status, (got if raw else json.loads(got or b"null"))
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read() or b"null")
        except urllib.error.URLError as e:
            raise Failure(f"{self.name} at port {self.port}: {method} {path}: {e.reason}")

    def submit(self, spec):
        """POST /v1/jobs; returns (job id, time.time_ns() when the 202 had arrived)."""
        st, body = self.http("POST", "/v1/jobs", spec)
        acked = time.time_ns()
        check(st == 202, "submission answered", st, body)
        return body["id"], acked

    def state(self, jid):
        st, body = self.http("GET", f"/v1/jobs/{jid}")
        check(st == 200, "GET job", jid, st, body)
        return body


# ---------------------------------------------------------------- the record and the rebuild

BLOCK = 4096
_versions = itertools.count(1)  # content versions: equal versions, equal bytes


class Blob:
    """One content of one inode: a version (cheap to compare) and the bytes."""
    __slots__ = ("ver", "data", "row")

    def __init__(self, data, row):
        self.ver, self.data, self.row = next(_versions), data, row


EMPTY = Blob(b"", 0)


def apply_blocks(old, size, blob):
    """The shim's snapshot format: `old` cut or zero-extended to `size`, then the blocks."""
    new = bytearray(size)
    new[:min(size, len(old))] = old[:size]
    at = 0
    while at < len(blob):
        (index,) = struct.unpack_from("=Q", blob, at)
        at += 8
        n = min(BLOCK, size - index * BLOCK)
        new[index * BLOCK:index * BLOCK + n] = blob[at:at + n]
        at += n
    return bytes(new)


class Tree:
    """The data directory as one walk saw it: root key, {dir key: [(key, type, name)]},
    {file key: (size, content id or bytes)}."""

    def __init__(self, root, dirs, files):
        self.root, self.dirs, self.files = root, dirs, files


def parse_tree(text):
    """The shim's tree file: "D\\t<key>" opens a directory, then its entries."""
    root, dirs, files, entries = None, {}, {}, None
    for line in text.splitlines():
        f = line.split("\t", 4)
        if f[0] == "D":
            root = root or f[1]
            entries = dirs.setdefault(f[1], [])
            continue
        key, kind, size, cid, name = f
        entries.append((key, kind, name))
        if kind == "f":
            files[key] = (int(size), int(cid))
    return Tree(root, dirs, files)


_libc = ctypes.CDLL(None, use_errno=True)


def inode_key(path):
    """The shim's "dev:ino:btime ns" of the inode at `path` (not followed), from statx(2): the
    birth time, which os.stat does not give on Linux, tells a reused inode number apart."""
    buf = ctypes.create_string_buffer(256)  # struct statx
    at_fdcwd, at_symlink_nofollow, mask = -100, 0x100, 0x1 | 0x100 | 0x800  # TYPE|INO|BTIME
    if _libc.statx(at_fdcwd, os.fsencode(path), at_symlink_nofollow, mask, buf) != 0:
        e = ctypes.get_errno()
        raise OSError(e, os.strerror(e), path)
    (got,) = struct.unpack_from("=I", buf, 0)
    check(got & 0x800, "statx gives no birth time for", path)
    (ino,) = struct.unpack_from("=Q", buf, 32)
    sec, nsec = struct.unpack_from("=qI", buf, 80)
    major, minor = struct.unpack_from("=II", buf, 136)
    return f"{(major << 32) | minor}:{ino}:{sec * 1000000000 + nsec}"


def walk_disk(data):
    """The data directory as the kill left it, as a Tree with the files' bytes: what a cut after
    the last record may leave beyond the durable state."""
    dirs, files = {}, {}

    def walk(path, depth):
        check(depth < 16, "directory loop at", path)
        entries = dirs.setdefault(inode_key(path), [])
        for e in sorted(os.scandir(path), key=lambda e: e.name):
            key = inode_key(e.path)
            kind = ("d" if e.is_dir(follow_symlinks=False) else
                    "f" if e.is_file(follow_symlinks=False) else
                    "l" if e.is_symlink() else "o")
            entries.append((key, kind, e.name))
            if kind == "d":
                walk(e.path, depth + 1)
            elif kind == "f":
                with open(e.path, "rb") as f:
                    content = f.read()
                files[key] = (len(content), content)
    walk(data, 0)
    return Tree(inode_key(data), dirs, files)


class Record:
    """What the shim logged for one run, and the disk at any cut rebuilt from it.

    At a cut after record k it holds the durable state (each file's last snapshot <= k, each
    directory's last listing <= k) and the disk as it was at the cut (the walk of record k+1,
    made before that call persisted anything; after the last record, the disk the kill left)."""

    def __init__(self, shadow, data):
        self.shadow = shadow
        self.rows = []
        with open(os.path.join(shadow, "log")) as f:
            for line in f:
                seq, ns, pid, kind, key, snap, size, tree, path = line.rstrip("\n").split("\t", 8)
                self.rows.append((int(seq), int(ns), int(pid), kind, key, int(snap), int(size),
                                  int(tree), path))
        check(self.rows, "the shim recorded no durability call (is LD_PRELOAD in effect?)")
        pids = {r[2] for r in self.rows}
        check(len(pids) == 1, "records of several processes:", pids)
        unsupported = [r for r in self.rows if r[3] == "U"]
        check(not unsupported, "sync/syncfs called, which the model cannot describe:",
              unsupported[:3])
        for i, r in enumerate(self.rows):
            check(r[0] == i + 1, "log out of sequence at", r)
            check(r[7] > 0, "record without a walk (POWERCUT_ROOT unset?):", r)
        self.times = [r[1] for r in self.rows]
        self.after_kill = walk_disk(data)  # before anything else touches it
        self.root = self.after_kill.root
        self.k = 0
        self.durable = {}    # inode key -> Blob of its latest snapshot <= k
        self.listing = {}    # dir key -> [(entry key, type, name)] of its latest listing <= k
        self.tree = None     # the walk that stands for the cut
        self.tree_id = None
        self.now = {}        # inode key -> Blob: its content when a walk last saw it
        self.last_seen = {}  # inode key -> the row of that walk
        self.min_size = {}   # inode key -> its smallest size seen since its latest snapshot
        self._walk(1)

    def _blob(self, snap):
        with open(os.path.join(self.shadow, "s", str(snap)), "rb") as f:
            return f.read()

    def _apply_snapshot(self, row):
        seq, _, _, kind, key, snap, size, _, _ = row
        if kind == "D":
            self.listing[key] = [tuple(line.split("\t", 2))
                                 for line in self._blob(snap).decode().splitlines() if line]
        elif kind == "F":
            old = self.durable.get(key, EMPTY).data
            self.durable[key] = Blob(apply_blocks(old, size, self._blob(snap)), seq)
            self.min_size[key] = size
        # E: the call failed, nothing became durable.

    def _walk(self, i):
        """Takes walk i (record i's; past the last record, the disk after the kill)."""
        if i <= len(self.rows):
            tid = self.rows[i - 1][7]
            if tid == self.tree_id:
                return  # nothing changed since the previous walk
            self.tree_id = tid
            tree = parse_tree(self._blob(tid).decode())
            check(tree.root == self.root, "walk", i, "of another data directory:", tree.root)
            for key, (size, cid) in tree.files.items():
                if cid:
                    old = self.now.get(key, EMPTY).data
                    self.now[key] = Blob(apply_blocks(old, size, self._blob(cid)), i)
                else:
                    check(key in self.now and len(self.now[key].data) == size,
                          "walk", i, "says", key, "unchanged, but it is not known")
        else:
            tree = self.after_kill
            for key, (size, content) in tree.files.items():
                if key not in self.now or self.now[key].data != content:
                    self.now[key] = Blob(content, i)
        for key, (size, _) in tree.files.items():
            self.last_seen[key] = i
            synced = len(self.durable[key].data) if key in self.durable else 0
            self.min_size[key] = min(self.min_size.get(key, synced), size)
        self.tree = tree

    def advance(self, k):
        """Applies the records up to k and takes walk k+1 (cuts are visited in increasing
        order)."""
        check(k >= self.k, "cuts out of order")
        while self.k < k:
            self.k += 1
            self._apply_snapshot(self.rows[self.k - 1])
            self._walk(self.k + 1)

    def time_after(self, k):
        """When record k+1 returned: a cut after k stands for a power loss before then."""
        return self.times[k] if k < len(self.times) else float("inf")


# ---------------------------------------------------------------- the models
#
# Each model says which directory listings a cut leaves and, for each file of them, its content
# as a (token, bytes getter) pair: equal tokens mean equal bytes, so that a state already checked
# is not checked again, and the bytes are built only for a state that is checked.

def _synced(rec, key):
    b = rec.durable.get(key, EMPTY)
    return ("d", b.ver), lambda: b.data


class Strict:
    """Directories and files as their last fsync left them (ALICE/CrashMonkey)."""
    name = "strict"

    @staticmethod
    def listing(rec):
        return rec.listing

    @staticmethod
    def content(rec, key):
        return _synced(rec, key)


class Namespace:
    """ext4's journal commits every create, rename and unlink made before any later fsync, of
    any file: the directories as they are at the cut; the files as synced, cut to the smallest
    size seen since (a truncation is journalled too), the blocks written since absent (delayed
    allocation). A file never synced since it was created is empty: the zero-length file after
    a rename that every replace-by-rename without fsync risks."""
    name = "namespace"

    @staticmethod
    def listing(rec):
        return rec.tree.dirs

    @staticmethod
    def content(rec, key):
        b = rec.durable.get(key, EMPTY)
        m = rec.min_size.get(key, 0)
        if m >= len(b.data):
            return _synced(rec, key)
        return ("d", b.ver, m), lambda: b.data[:m]


class NamespaceZeros(Namespace):
    """As namespace, but a file's size is its size at the cut, zero-filled past what was synced
    (the size made durable before the data: XFS, ext4 data=writeback)."""
    name = "namespace-zeros"

    @staticmethod
    def content(rec, key):
        b = rec.durable.get(key, EMPTY)
        m, size = rec.min_size.get(key, 0), rec.tree.files[key][0]
        if m >= len(b.data) and size == len(b.data):
            return _synced(rec, key)
        return ("z", b.ver, m, size), lambda: b.data[:m] + bytes(size - m)


def _now(rec, key):
    """The inode's content at the cut (or, removed by then, when last seen), if that is later
    than its last snapshot; else None."""
    b = rec.durable.get(key)
    n = rec.now.get(key)
    if n is None or (b is not None and key not in rec.tree.files and
                     rec.last_seen[key] <= b.row):
        return None
    return n


class Unsynced(Strict):
    """Directories as synced (strict's listing), files as they are at the cut: what was written
    since a file's last fsync reached the disk anyway (writeback). Nothing may trust an
    unsynced file to be absent or short."""
    name = "unsynced"

    @staticmethod
    def content(rec, key):
        n = _now(rec, key)
        if n is None or n.data == rec.durable.get(key, EMPTY).data:
            return _synced(rec, key)
        return ("n", n.ver), lambda: n.data


class UnsyncedTorn(Unsynced):
    """As unsynced, but only some of the blocks written since the last fsync reached the disk:
    of each block rewritten in place the old or the new one, of the appended ones a prefix (the
    choice pseudo-random, fixed by the two contents). Nothing may trust an unsynced file to be
    either absent or complete."""
    name = "unsynced-torn"

    @staticmethod
    def content(rec, key):
        n = _now(rec, key)
        b = rec.durable.get(key, EMPTY)
        if n is None or n.data == b.data:
            return _synced(rec, key)
        return ("t", b.ver, n.ver), lambda: torn(b.data, n.data, f"{b.ver}/{n.ver}")


def torn(synced, now, seed):
    """`synced` with some of the changes that make it `now`: each differing block in place old
    or new, a prefix of the appended blocks; a truncation there or not."""
    rnd = random.Random(seed)
    common = min(len(synced), len(now))
    out = bytearray(synced[:common])
    for at in range(0, common, BLOCK):
        if synced[at:at + BLOCK] != now[at:at + BLOCK] and rnd.random() < 0.5:
            out[at:at + BLOCK] = now[at:at + BLOCK]
    if len(now) > len(synced):
        appended = -(-(len(now) - common) // BLOCK)
        out += now[common:common + rnd.randint(0, appended) * BLOCK]
    elif rnd.random() < 0.5:
        out += synced[common:]  # the truncation did not reach the disk
    return bytes(out)


MODELS = (Strict, Namespace, NamespaceZeros, Unsynced, UnsyncedTorn)


class State:
    """The disk as `model` leaves it at the current cut of `rec`: directories (relative paths)
    and files ({relative path: (token, bytes getter)})."""

    def __init__(self, rec, model):
        self.dirs, self.files = [], {}
        listing = model.listing(rec)

        def fill(dir_key, rel, depth):
            check(depth < 16, "directory loop at", rel)
            for key, kind, name in listing.get(dir_key, []):
                p = f"{rel}{name}"
                if kind == "d":
                    self.dirs.append(p)
                    fill(key, p + "/", depth + 1)
                elif kind == "f":
                    self.files[p] = model.content(rec, key)
        fill(rec.root, "", 0)
        self.key = (tuple(sorted(self.dirs)),
                    tuple(sorted((p, tok) for p, (tok, _) in self.files.items())))

    def catalog_key(self):
        """What check_catalog reads: the catalog's files and the payloads."""
        return tuple(sorted((p, tok) for p, (tok, _) in self.files.items()
                            if p.startswith(("catalog.sqlite", "payloads/"))))

    def resumable(self, jobs):
        """The jobs still to run that hold a checkpoint and its partial payload: they must
        resume from them (a power loss at any moment, a payload commit's included, resumes from
        the last checkpoint written: docs/operations.md). Else a checkpoint lost to a rename
        without fsync, or a partial torn for want of its journal, would pass unseen: the job
        starts again and succeeds. (Fake-runner jobs have no partial payload.)"""
        return {j for j, st in jobs.items() if st in ("queued", "running") and
                f"checkpoints/{j}.ckpt" in self.files and f"payloads/{j}.h5.partial" in self.files}

    def job_files(self):
        """The jobs' files (not the catalog's, not demlabd's own): what recovery reads beyond
        the catalog."""
        return tuple(sorted((p, tok) for p, (tok, _) in self.files.items()
                            if not p.startswith(("catalog.sqlite", "demlabd."))))

    def materialise(self, into):
        """Writes the state as a data directory `into`."""
        os.makedirs(into)
        for d in sorted(self.dirs):
            os.makedirs(os.path.join(into, d))
        for p, (_, content) in self.files.items():
            with open(os.path.join(into, p), "wb") as f:
                f.write(content())


def check_catalog(state, required, where, scratch, sha_memo):
    """The catalog as rebuilt: intact, holding `required`, every success's payload whole.
    Returns {job id: state}."""
    if "catalog.sqlite" not in state.files:
        check(not required, where, "no catalog.sqlite, but", len(required),
              "jobs were acknowledged:", sorted(required)[:5])
        return {}
    # SQLite reads (and on open may rewrite) only these: a copy of them, not the whole tree.
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    for p, (_, content) in state.files.items():
        if p.startswith("catalog.sqlite"):
            with open(os.path.join(scratch, p), "wb") as f:
                f.write(content())
    con = sqlite3.connect(f"file:{os.path.join(scratch, 'catalog.sqlite')}?mode=rw", uri=True)
    try:
        ic = con.execute("PRAGMA integrity_check").fetchall()
        check(ic == [("ok",)], where, "integrity_check:", ic[:5])
        tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        jobs = dict(con.execute("SELECT id, state FROM jobs")) if "jobs" in tables else {}
        missing = sorted(set(required) - set(jobs))
        check(not missing, where, len(missing), "acknowledged jobs are not in the catalog:",
              missing[:5], f"(of {len(required)} acknowledged, {len(jobs)} in the catalog)")
        rows = con.execute("SELECT r.job_id, r.payload_path, r.payload_size, r.payload_sha256 "
                           "FROM results r JOIN jobs j ON j.id=r.job_id "
                           "WHERE j.state='succeeded'").fetchall() if "results" in tables else []
    finally:
        con.close()
    for jid, rel, size, sha in rows:
        check(rel.startswith("payloads/"), where, "job", jid, "has its payload outside "
              "payloads/:", rel)  # the state's key covers payloads/ only
        check(rel in state.files, where, "job", jid, "succeeded but its payload", rel,
              "is missing")
        tok, content = state.files[rel]
        if tok not in sha_memo:
            data = content()
            sha_memo[tok] = (len(data), hashlib.sha256(data).hexdigest())
        got, digest = sha_memo[tok]
        check(got == size, where, "job", jid, "succeeded but its payload", rel, "has", got,
              "bytes, the catalog says", size)
        check(digest == sha, where, "job", jid, "succeeded but its payload", rel,
              "does not match its SHA-256")
    return jobs


def recover_and_finish(binary, data, args, jobs, resumable, where, timeout):
    """demlabd (no shim) on a rebuilt directory: it starts and finishes every job whole, and
    those in `resumable` from their checkpoints."""
    d = Daemon(binary, data, args, dict(os.environ), "recovered")
    try:
        end = time.monotonic() + timeout
        for jid in sorted(jobs):
            while True:
                j = d.state(jid)
                if j["state"] in ("succeeded", "failed", "cancelled"):
                    break
                check(time.monotonic() < end, where, "job", jid, "still", j["state"],
                      "after", timeout, "s")
                time.sleep(0.05)
            check(j["state"] == "succeeded" or
                  (j["state"] == "failed" and (j.get("error") or {}).get("kind") == "user"),
                  where, "job", jid, "ended", j["state"], "after recovery:", j.get("error"))
            if j["state"] != "succeeded":
                continue
            st, res = d.http("GET", f"/v1/results/{jid}")
            check(st == 200, where, "GET result", jid, st, res)
            st, body = d.http("GET", f"/v1/results/{jid}/payload", raw=True)
            check(st == 200, where, "GET payload", jid, st, body)
            check(hashlib.sha256(body).hexdigest() == res["payload"]["sha256"], where, "job",
                  jid, "payload download does not match its SHA-256")
            if jid in resumable:
                summary = res.get("summary") or {}
                summary = json.loads(summary) if isinstance(summary, str) else summary
                check(summary.get("resumed") is True, where, "job", jid, "held a checkpoint "
                      "and its partial payload at the cut, but started again (see the "
                      "\"checkpoint not used\" notice in recovered.log)")
    except Failure as e:
        if not str(e).startswith(where):
            raise Failure(f"{where} {e}") from e
        raise
    finally:
        rc = d.stop(signal.SIGTERM)
    check(rc == 0, where, "recovered daemon exited", rc, "on SIGTERM")


def cut_points(rec, acks, n_even):
    """Every cut where the run has at most n_even records; else n_even cuts spread over it, the
    cuts on both sides of each 202, and the last."""
    n = len(rec.rows)
    if n <= n_even:
        return list(range(n + 1))
    cuts = {0, n}
    cuts.update(round(i * n / n_even) for i in range(1, n_even))
    for t in acks.values():
        # The last record returned before the 202: a cut after it is the first one that must
        # hold the job; the cut before it need not.
        k = max((i + 1 for i, tr in enumerate(rec.times) if tr < t), default=0)
        cuts.update(c for c in (k - 1, k) if 0 <= c <= n)
    return sorted(cuts)


class Recoveries:
    """Which cuts demlabd recovers, per model. Strict: the last cut and cuts spread over the
    rest. The others, whose recoveries are worth what they add to the strict ones and to the
    catalog checks of every cut: the n_lax cuts whose job files (payloads, checkpoints, the
    assembly cache: what recovery reads beyond the catalog) this model changes the most, first
    those of jobs that must resume from a checkpoint; and the last cut, unless its state is the
    strict one. Ties go to the later cut: less work left to redo, and the payload's commits come
    late. The best cuts so far wait materialised, and are recovered after the last cut."""

    def __init__(self, models, cuts, n_strict, n_lax, recover, root):
        self.cuts, self.n_lax, self.recover, self.root = cuts, n_lax, recover, root
        self.strict = {cuts[-1]} | {cuts[(i * len(cuts)) // n_strict] for i in range(1, n_strict)}
        # heaps of (score, i, data dir, jobs, resumable, where, state key)
        self.best = {m.name: [] for m in models}
        self.seen = {m.name: set() for m in models}

    def offer(self, model, i, state, strict_state, jobs, where):
        """Called for every model at every cut i, in order."""
        if model is Strict:
            if self.cuts[i] in self.strict:
                self._run(self._materialise(state, model, i), jobs, state.resumable(jobs), where)
            return
        resumable = state.resumable(jobs)
        if i + 1 == len(self.cuts):
            picked = sorted(self.best[model.name])
            for _, _, data, jobs_, resumable_, where_, _ in picked:
                self._run(data, jobs_, resumable_, where_)
            if state.key != strict_state.key and state.key not in {b[-1] for b in picked}:
                self._run(self._materialise(state, model, i), jobs, resumable, where)
            return
        if state.key == strict_state.key or state.key in self.seen[model.name]:
            return
        self.seen[model.name].add(state.key)
        changed = {p for p, _ in set(state.job_files()) ^ set(strict_state.job_files())}
        if not changed:
            return
        moved = sum(any(p.startswith((f"checkpoints/{j}.", f"payloads/{j}.")) for p in changed)
                    for j in resumable)
        best = self.best[model.name]
        score = (moved, len(changed), i)
        if len(best) == self.n_lax and score <= best[0][0]:
            return
        if len(best) == self.n_lax:
            shutil.rmtree(os.path.dirname(heapq.heappop(best)[2]))
        heapq.heappush(best, (score, i, self._materialise(state, model, i), jobs, resumable,
                              where, state.key))

    def _materialise(self, state, model, i):
        data = cut_dir(self.root, model, self.cuts[i])
        state.materialise(data)
        return data

    def _run(self, data, jobs, resumable, where):
        t0 = time.monotonic()
        self.recover(data, jobs, resumable, where)
        shutil.rmtree(os.path.dirname(data))
        log(f"{where} recovered: {len(jobs)} jobs finished, {len(resumable)} from a checkpoint, "
            f"in {time.monotonic() - t0:.1f} s")


def cut_dir(root, model, k):
    return os.path.join(root, f"{model.name}-cut{k}", "data")


def check_run(name, rec, acks, a, root, args, n_recover, n_lax, timeout):
    """Every model at every cut: the catalog checks (once per distinct state), and demlabd's
    recovery on some cuts."""
    models = a.models
    cuts = cut_points(rec, acks, a.cuts)
    recovered = {m.name: 0 for m in models}

    def recover(data, jobs, resumable, where):
        recovered[where.split(", ")[1]] += 1
        recover_and_finish(a.demlabd, data, args, jobs, resumable, where, timeout)

    plan = Recoveries(models, cuts, n_recover, n_lax, recover, os.path.join(root, name))
    checked = {}  # (acknowledged jobs, catalog_key) -> its jobs, checked by some model
    distinct = {m.name: 0 for m in models}  # states each model was the first to check
    sha_memo = {}
    scratch = os.path.join(root, f"{name}-catalog")
    t0 = time.monotonic()
    for i, k in enumerate(cuts):
        rec.advance(k)
        required = {j for j, t in acks.items() if t < rec.time_after(k)}
        strict_state = None
        for model in models:
            where = (f"{name}, {model.name}, cut after record {k}/{len(rec.rows)} "
                     f"({len(required)} jobs acknowledged):")
            state = State(rec, model)
            strict_state = strict_state or state
            key = (tuple(sorted(required)), state.catalog_key())
            if key not in checked:
                try:
                    checked[key] = check_catalog(state, required, where, scratch, sha_memo)
                except Failure:
                    state.materialise(cut_dir(os.path.join(root, name), model, k))  # for --keep
                    raise
                distinct[model.name] += 1
            plan.offer(model, i, state, strict_state, checked[key], where)
    summary = "; ".join(f"{m} {distinct[m]} checked, {recovered[m]} recovered" for m in distinct)
    log(f"{name}: {len(cuts)} cuts of {len(rec.rows)} records, distinct states: {summary}; "
        f"{time.monotonic() - t0:.1f} s")
    return len(cuts)


def shim_env(binary, shim, shadow, data):
    """LD_PRELOAD for the shim; a sanitizer runtime linked into demlabd must come first."""
    env = dict(os.environ, POWERCUT_DIR=shadow, POWERCUT_ROOT=data)
    preload = [shim]
    ldd = subprocess.run(["ldd", binary], capture_output=True, text=True).stdout
    for line in ldd.splitlines():
        parts = line.split()
        if parts and parts[0].startswith("libasan") and len(parts) >= 3:
            preload.insert(0, parts[2])
    env["LD_PRELOAD"] = ":".join(preload)
    return env


def run_fake(a, root):
    """A stream of fake jobs: some finish, some run, some wait; kill -9 mid-stream."""
    data, shadow = os.path.join(root, "fake", "data"), os.path.join(root, "fake", "shadow")
    os.makedirs(data)
    os.makedirs(shadow)
    args = ["--runner", "fake", "--workers", "2", "--fake-steps", "10", "--fake-step-ms", "15",
            "--progress-interval-ms", "20"]
    d = Daemon(a.demlabd, data, args, shim_env(a.demlabd, a.shim, shadow, data), "fake")
    acks = {}
    for seed in range(1, 11):
        jid, t = d.submit(fake_spec(seed))
        acks[jid] = t
        time.sleep(0.03)
    first = sorted(acks)
    wait_for("four fake jobs to succeed",
             lambda: sum(d.state(j)["state"] == "succeeded" for j in first) >= 4, 60)
    for seed in range(11, 21):
        jid, t = d.submit(fake_spec(seed))
        acks[jid] = t
    d.stop(signal.SIGKILL)
    log(f"fake run: {len(acks)} jobs acknowledged, killed")
    rec = Record(shadow, data)
    return check_run("fake", rec, acks, a, root, args, 6, 2, 60)


def run_real(a, root):
    """Two small real jobs (HDF5 payload, checkpoints): one finishes, kill -9 during the next."""
    data, shadow = os.path.join(root, "real", "data"), os.path.join(root, "real", "shadow")
    os.makedirs(data)
    os.makedirs(shadow)
    args = ["--runner", "real", "--workers", "1", "--runner-threads", "1"]
    d = Daemon(a.demlabd, data, args, shim_env(a.demlabd, a.shim, shadow, data), "real")
    first, t = d.submit(real_spec(1, 0.004, 20000))
    jid, t2 = d.submit(real_spec(2, 0.01, 250))
    acks = {first: t, jid: t2}
    wait_for("the first real job to succeed", lambda: d.state(first)["state"] == "succeeded",
             120)
    # Part-way through the second job: a checkpoint or a payload commit behind it.
    wait_for("the second real job to progress",
             lambda: (d.state(jid).get("progress") or 0) > 0.4, 120)
    state_at_kill = d.state(jid)["state"]
    d.stop(signal.SIGKILL)
    # Running is the case meant (a kill mid-job); a job that raced to its end still leaves a
    # record of a whole run to cut, so it is said, not failed.
    log(f"real run: {len(acks)} jobs acknowledged, killed with the second job {state_at_kill}")
    rec = Record(shadow, data)
    return check_run("real", rec, acks, a, root, args, 5, 3, 120)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--demlabd", required=True)
    ap.add_argument("--shim", required=True)
    ap.add_argument("--cuts", type=int, default=1000,
                    help="cuts per run: every one up to this many records, else this many spread")
    ap.add_argument("--only", choices=("fake", "real"), help="one run only")
    ap.add_argument("--model", action="append", choices=[m.name for m in MODELS],
                    help="check only these models, and strict, which the others are compared "
                    "with (default: all)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory")
    a = ap.parse_args()
    a.models = [m for m in MODELS if m is Strict or not a.model or m.name in a.model]
    root = tempfile.mkdtemp(prefix="demlab-powercut-")
    t0 = time.monotonic()
    ok = False
    try:
        total = 0
        if a.only in (None, "fake"):
            total += run_fake(a, root)
        if a.only in (None, "real"):
            total += run_real(a, root)
        ok = True
        print(f"powercut ok: {total} cuts in {time.monotonic() - t0:.1f} s", flush=True)
    except Failure as e:
        print(f"FAILED: {e}", flush=True)
    finally:
        for name, pid in list(started):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if a.keep or not ok:
            print(f"powercut: files kept in {root}", flush=True)
        else:
            shutil.rmtree(root, ignore_errors=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
