#!/usr/bin/python3
"""Power-loss test of demlabd: no acknowledged job is lost, no result is torn, at any cut.

    powercut_test.py --demlabd PATH --shim PATH [--cuts N] [--only fake|real] [--keep]

Model (strict POSIX, ALICE/CrashMonkey style): after a power cut a file holds exactly what its
last completed fsync/fdatasync made durable, a directory exactly the entries of its last
completed fsync/fdatasync; nothing else survives. powercut_shim.c, preloaded into demlabd,
records each such call (a sequence number, the time it returned, the file's content or the
directory's listing). After a run that ends in kill -9, the disk as a cut after record k would
leave it is rebuilt for every k (past --cuts records, for --cuts spread ones and those on both
sides of each 202): starting from the data directory as it was before the daemon
started (empty), each directory gets its latest listing <= k (never synced: empty, as it was
created after the start), each file name the content of its inode's latest snapshot <= k (none:
an empty file).

A cut after record k stands for a power loss at any moment before record k+1 returned, so
every job whose 202 arrived before that moment must be in the catalog. Checked at every cut:
  - PRAGMA integrity_check of the catalog is ok;
  - every job acknowledged (202) before record k+1 is in the catalog;
  - every job the catalog says succeeded has its payload, of the recorded size and SHA-256.
And on some cuts (the last included) demlabd, without the shim, is started on the rebuilt
directory: it must start, and every job in the catalog must reach succeeded (or failed with a
user error, never one of the recovery) with a payload whose download matches its SHA-256.

Two runs: fake-runner jobs (a stream of submissions, some finished, killed mid-stream), and two
small real jobs (HDF5 payloads through the journalled driver, checkpoints), killed mid-job.
Exit 0 and "powercut ok" on success; "FAILED: ..." and exit 1 on the first violation.

Limits of the model: it does not explore the extra states a real file system may leave (a
rename durable without its directory's fsync, a file with some unsynced blocks), only the
strict one; writes through O_SYNC/O_DSYNC descriptors, msync and sync_file_range are not
modelled (demlabd uses none of them: strace of both runners); an inode is known by device,
number and birth time, so a reused inode number is told apart only where statx gives a birth
time.
"""
import argparse
import hashlib
import json
import os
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

class Record:
    """What the shim logged for one run, and the disk at any cut rebuilt from it."""

    def __init__(self, shadow, data):
        self.shadow = shadow
        self.rows = []
        with open(os.path.join(shadow, "log")) as f:
            for line in f:
                seq, ns, pid, kind, key, snap, size, path = line.rstrip("\n").split("\t", 7)
                self.rows.append((int(seq), int(ns), int(pid), kind, key, int(snap), int(size),
                                  path))
        check(self.rows, "the shim recorded no durability call (is LD_PRELOAD in effect?)")
        pids = {r[2] for r in self.rows}
        check(len(pids) == 1, "records of several processes:", pids)
        unsupported = [r for r in self.rows if r[3] == "U"]
        check(not unsupported, "sync/syncfs called, which the model cannot describe:",
              unsupported[:3])
        for i, r in enumerate(self.rows):
            check(r[0] == i + 1, "log out of sequence at", r)
        st = os.stat(data)
        want = f"{(os.major(st.st_dev) << 32) | os.minor(st.st_dev)}:{st.st_ino}:"
        roots = {r[4] for r in self.rows if r[3] == "D" and r[4].startswith(want)}
        check(len(roots) <= 1, "several inodes for the data directory", roots)
        # A data directory never synced: nothing in it can survive (an empty root).
        self.root = roots.pop() if roots else want + "?"
        self.times = [r[1] for r in self.rows]
        self.k = 0
        self.content = {}   # inode key -> bytearray, as of record self.k
        self.listing = {}   # inode key -> [(entry key, type, name)]

    def advance(self, k):
        """Applies the records up to k (cuts are visited in increasing order)."""
        check(k >= self.k, "cuts out of order")
        for seq, _, _, kind, key, snap, size, _ in self.rows[self.k:k]:
            with open(os.path.join(self.shadow, "s", str(snap)), "rb") as f:
                blob = f.read()
            if kind == "D":
                self.listing[key] = [tuple(line.split("\t", 2))
                                     for line in blob.decode().splitlines() if line]
                continue
            old = self.content.get(key, b"")
            new = bytearray(size)
            new[:min(size, len(old))] = old[:size]
            at = 0
            while at < len(blob):
                (index,) = struct.unpack_from("=Q", blob, at)
                at += 8
                n = min(4096, size - index * 4096)
                new[index * 4096:index * 4096 + n] = blob[at:at + n]
                at += n
            self.content[key] = new
        self.k = k

    def materialise(self, into):
        """Writes the durable state at the current cut as a data directory `into`."""
        os.makedirs(into)

        def fill(dir_key, path, depth):
            check(depth < 16, "directory loop at", path)
            for key, kind, name in self.listing.get(dir_key, []):
                p = os.path.join(path, name)
                if kind == "d":
                    os.mkdir(p)
                    fill(key, p, depth + 1)
                elif kind == "f":
                    with open(p, "wb") as f:
                        f.write(self.content.get(key, b""))
        fill(self.root, into, 0)

    def time_after(self, k):
        """When record k+1 returned: a cut after k stands for a power loss before then."""
        return self.times[k] if k < len(self.times) else float("inf")


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def check_catalog(data, required, where):
    """The catalog as rebuilt: intact, holding `required`, every success's payload whole.
    Returns {job id: state}."""
    cat = os.path.join(data, "catalog.sqlite")
    if not os.path.exists(cat):
        check(not required, where, "no catalog.sqlite, but", len(required),
              "jobs were acknowledged:", sorted(required)[:5])
        return {}
    con = sqlite3.connect(f"file:{cat}?mode=rw", uri=True)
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
        p = os.path.join(data, rel)
        check(os.path.isfile(p), where, "job", jid, "succeeded but its payload", rel,
              "is missing")
        got = os.path.getsize(p)
        check(got == size, where, "job", jid, "succeeded but its payload", rel, "has", got,
              "bytes, the catalog says", size)
        check(sha256_file(p) == sha, where, "job", jid, "succeeded but its payload", rel,
              "does not match its SHA-256")
    return jobs


def recover_and_finish(binary, data, args, jobs, where, timeout):
    """demlabd (no shim) on a rebuilt directory: it starts and finishes every job whole."""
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


def check_run(name, rec, acks, binary, args, root, n_even, n_recover, timeout):
    cuts = cut_points(rec, acks, n_even)
    # Recovery runs on the last cut and on cuts spread over the rest.
    recover = {cuts[-1]} | {cuts[(i * len(cuts)) // n_recover] for i in range(1, n_recover)}
    t0 = time.monotonic()
    for k in cuts:
        rec.advance(k)
        where = f"{name}, cut after record {k}/{len(rec.rows)}:"
        data = os.path.join(root, f"{name}-cut{k}", "data")
        rec.materialise(data)
        required = {j for j, t in acks.items() if t < rec.time_after(k)}
        if k in recover:
            pristine = data + ".pristine"
            shutil.copytree(data, pristine)
        jobs = check_catalog(data, required, where)
        if k in recover:
            # The daemon starts on the cut as it was, not as the check's sqlite3 left it.
            shutil.rmtree(data)
            os.rename(pristine, data)
            recover_and_finish(binary, data, args, jobs, where, timeout)
            log(f"{where} recovered: {len(jobs)} jobs finished "
                f"({len(required)} acknowledged before the cut)")
        shutil.rmtree(os.path.dirname(data))
    log(f"{name}: {len(cuts)} cuts checked ({len(recover)} recovered by demlabd) over "
        f"{len(rec.rows)} records in {time.monotonic() - t0:.1f} s")
    return len(cuts)


def shim_env(binary, shim, shadow):
    """LD_PRELOAD for the shim; a sanitizer runtime linked into demlabd must come first."""
    env = dict(os.environ, POWERCUT_DIR=shadow)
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
    d = Daemon(a.demlabd, data, args, shim_env(a.demlabd, a.shim, shadow), "fake")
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
    return check_run("fake", rec, acks, a.demlabd, args, root, a.cuts, 6, 60)


def run_real(a, root):
    """Two small real jobs (HDF5 payload, checkpoints): one finishes, kill -9 during the next."""
    data, shadow = os.path.join(root, "real", "data"), os.path.join(root, "real", "shadow")
    os.makedirs(data)
    os.makedirs(shadow)
    args = ["--runner", "real", "--workers", "1", "--runner-threads", "1"]
    d = Daemon(a.demlabd, data, args, shim_env(a.demlabd, a.shim, shadow), "real")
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
    return check_run("real", rec, acks, a.demlabd, args, root, a.cuts, 5, 120)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--demlabd", required=True)
    ap.add_argument("--shim", required=True)
    ap.add_argument("--cuts", type=int, default=1000,
                    help="cuts per run: every one up to this many records, else this many spread")
    ap.add_argument("--only", choices=("fake", "real"), help="one run only")
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory")
    a = ap.parse_args()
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
