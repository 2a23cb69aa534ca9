"""A private single-node Slurm (munged, slurmctld, slurmd) and demlabd processes for the
cluster test and the cluster benchmark. Everything lives in one temp dir; every process it
starts is recorded in `started` and stopped by pid (cleanup()). Stdlib only.
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request

SKIP = 77
T0 = time.monotonic()
DEADLINE = T0 + 170  # well inside ctest's TIMEOUT, so cleanup always runs
started = []  # (name, pid) of everything this test started, stopped in reverse order


def log(msg):
    print(f"[{time.monotonic() - T0:6.1f}s] {msg}", flush=True)


def skip(msg):
    print(f"SKIP: {msg}", flush=True)
    sys.exit(SKIP)


class Failure(Exception):
    pass


def check(cond, msg):
    if not cond:
        raise Failure(msg)
    log(f"ok: {msg}")


def wait_for(what, fn, timeout, interval=0.1):
    end = min(time.monotonic() + timeout, DEADLINE)
    while time.monotonic() < end:
        v = fn()
        if v:
            return v
        time.sleep(interval)
    raise Failure(f"timed out after {timeout:.0f} s waiting for {what}")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def pid_alive(pid):
    try:
        os.kill(pid, 0)
        return True
    except OSError:
        return False


def cleanup():
    """SIGTERM to everything still running (newest first), then wait for all together: the
    Slurm daemons take ~2 s each to exit, so waiting in turn would double that."""
    procs = list(reversed(started))
    started.clear()
    for _, pid in procs:
        try:
            os.kill(pid, signal.SIGTERM)
        except OSError:
            pass
    end = time.monotonic() + 10
    for name, pid in procs:
        while time.monotonic() < end and pid_alive(pid):
            try:  # reap our own children
                os.waitpid(pid, os.WNOHANG)
            except ChildProcessError:
                pass
            time.sleep(0.05)
        if pid_alive(pid):
            os.kill(pid, signal.SIGKILL)
            log(f"{name} ({pid}) needed SIGKILL")


def run(argv, env=None, timeout=20, check_rc=True):
    r = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=timeout)
    if check_rc and r.returncode != 0:
        raise Failure(f"{' '.join(argv)} exited {r.returncode}: {r.stderr.strip()}")
    return r


# ---------------------------------------------------------------- Slurm on this machine


def tiny_spec(gamma_max):
    """The 32-disk Series III experiment every cluster job runs (a shared cached packing)."""
    return {"schema_version": 1, "series": "III", "seed": 1,
            "assembly": {"generate": {"particles": 32, "aspect": 1.0, "max_unbalanced": 0.01}},
            "loading": {"gamma_max": gamma_max, "n": 2, "phi": 0.0,
                        "rate": {"inertial_number": 1e-3}},
            "outputs": {"profile_interval": 0.001, "timeseries_interval": 0.0005, "slices": 4}}


class Cluster:
    def __init__(self, root):
        self.root = root
        self.munge = os.path.join(root, "munge")
        self.sl = os.path.join(root, "slurm")
        self.conf = os.path.join(self.sl, "slurm.conf")
        self.env = dict(os.environ, SLURM_CONF=self.conf)
        self.host = socket.gethostname().split(".")[0]

    def start_munge(self):
        # A private munged: its own key and socket, so a system munged (or another test) is
        # neither needed nor disturbed. munged insists on a 0700 key dir and a reachable socket.
        key_dir = os.path.join(self.munge, "key")
        os.makedirs(key_dir)
        os.chmod(self.root, 0o755)
        os.chmod(self.munge, 0o755)
        shutil.chown(self.munge, "munge", "munge")
        shutil.chown(key_dir, "munge", "munge")
        os.chmod(key_dir, 0o700)
        self.key = os.path.join(key_dir, "munge.key")
        self.sock = os.path.join(self.munge, "munge.sock")
        run(["runuser", "-u", "munge", "--", "mungekey", "-c", "-k", self.key])
        pidf = os.path.join(self.munge, "munged.pid")
        r = run(["runuser", "-u", "munge", "--", "munged", f"--socket={self.sock}",
                 f"--key-file={self.key}", f"--pid-file={pidf}",
                 f"--log-file={os.path.join(self.munge, 'munged.log')}",
                 f"--seed-file={os.path.join(key_dir, 'seed')}"], check_rc=False)
        if r.returncode != 0:
            skip(f"munged does not start here: {r.stderr.strip()}")
        started.append(("munged", int(open(pidf).read())))

    def write_conf(self):
        for d in ("ctld", "d", "log"):
            os.makedirs(os.path.join(self.sl, d), exist_ok=True)
        self.ctld_port, self.d_port = free_port(), free_port()
        conf = f"""ClusterName=demlabtest
SlurmctldHost={self.host}(127.0.0.1)
SlurmctldPort={self.ctld_port}
SlurmdPort={self.d_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={self.sock}
StateSaveLocation={self.sl}/ctld
SlurmdSpoolDir={self.sl}/d
SlurmctldPidFile={self.sl}/slurmctld.pid
SlurmdPidFile={self.sl}/slurmd.pid
SlurmctldLogFile={self.sl}/log/slurmctld.log
SlurmdLogFile={self.sl}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MinJobAge=600
SlurmdTimeout=3
MessageTimeout=2
KillWait=5
MpiDefault=none
SwitchType=switch/none
MailProg=/bin/true
NodeName={self.host} NodeAddr=127.0.0.1 CPUs=2 RealMemory=1024 State=UNKNOWN
PartitionName=demlab Nodes={self.host} Default=YES MaxTime=INFINITE State=UP
"""
        with open(self.conf, "w") as f:
            f.write(conf)

    def start_daemon(self, name):
        pidf = os.path.join(self.sl, f"{name}.pid")
        if os.path.exists(pidf):
            os.remove(pidf)
        r = run([name, "-f", self.conf], env=self.env, check_rc=False)
        if r.returncode != 0:
            skip(f"{name} does not start here: {r.stderr.strip()}")
        pid = int(wait_for(f"{name} pid file", lambda: os.path.exists(pidf) and
                           open(pidf).read().strip(), 10))
        started.append((name, pid))
        return pid

    def start(self):
        """munged, the configuration, slurmctld and slurmd: a one-node cluster, in that order."""
        self.start_munge()
        self.write_conf()
        self.start_daemon("slurmctld")
        self.start_daemon("slurmd")

    def kill_slurmd(self):
        """Node death: slurmd and every process of the node's jobs, by pid, with SIGKILL."""
        pid = [p for n, p in started if n == "slurmd"][-1]
        os.kill(pid, signal.SIGKILL)
        started.remove(("slurmd", pid))
        return pid

    def sinfo_state(self):
        r = run(["sinfo", "-h", "-o", "%T"], env=self.env, check_rc=False, timeout=5)
        return r.stdout.strip()

    def squeue(self):
        r = run(["squeue", "--me", "-h", "-t", "all", "-o", "%i|%j|%T"], env=self.env,
                timeout=10)
        rows = []
        for line in r.stdout.splitlines():
            i, n, s = line.split("|")
            rows.append((i, n, s))
        return rows

    def stop(self):
        # End every job of this private cluster first, so no slurmstepd outlives slurmd.
        run(["scancel", "--me", "--full"], env=self.env, check_rc=False, timeout=10)
        try:
            wait_for("jobs to end", lambda: not any(
                s in ("RUNNING", "PENDING", "COMPLETING") for _, _, s in self.squeue()), 10)
        except Exception:
            pass


# ---------------------------------------------------------------- demlabd and its API


class Demlabd:
    def __init__(self, binary, data, args, env, name, cwd=None):
        self.data, self.name = data, name
        os.makedirs(data, exist_ok=True)
        portf = os.path.join(data, "demlabd.port")
        if os.path.exists(portf):
            os.remove(portf)
        self.logf = open(os.path.join(os.path.dirname(data), f"{name}.log"), "ab")
        self.p = subprocess.Popen([binary, "--data", data, "--port", "0", "--log-format",
                                   "json"] + args, env=env, stdout=self.logf,
                                  stderr=subprocess.STDOUT, cwd=cwd)
        started.append((name, self.p.pid))
        def port():
            if self.p.poll() is not None:
                self.logf.flush()
                tail = open(self.logf.name, errors="replace").readlines()[-5:]
                raise Failure(f"{name} exited {self.p.returncode}: {''.join(tail)}")
            return os.path.exists(portf) and open(portf).read().strip()

        self.port = int(wait_for(f"{name} port", port, 30))
        check(self.p.poll() is None, f"{name} is up on port {self.port}")

    def kill(self, sig=signal.SIGKILL):
        self.p.send_signal(sig)
        self.p.wait(timeout=20)
        started.remove((self.name, self.p.pid))
        self.logf.close()

    def http(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(f"http://127.0.0.1:{self.port}{path}", data=data,
                                     method=method,
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=10) as r:
                return r.status, json.loads(r.read() or b"null")
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read() or b"null")

    def job(self, jid):
        st, j = self.http("GET", f"/v1/jobs/{jid}")
        if st != 200:
            raise Failure(f"GET /v1/jobs/{jid}: {st} {j}")
        return j

    def submit(self, body):
        st, j = self.http("POST", "/v1/jobs?force=true", body)
        if st not in (200, 202):
            raise Failure(f"POST /v1/jobs: {st} {j}")
        return j.get("job_ids") or [j["id"]]

    def wait_state(self, jid, states, timeout):
        return wait_for(f"job {jid} in {states}", lambda: self.job(jid)["state"] in states and
                        self.job(jid), timeout, 0.2)

    def events(self, jid):
        # Not the SSE stream: read the catalog copy the test owns (read-only SQL).
        r = run(["sqlite3", os.path.join(self.data, "catalog.sqlite"),
                 f"SELECT type, data FROM events WHERE job_id='{jid}' ORDER BY id"],
                check_rc=False)
        return r.stdout


def datasets(path):
    import h5py
    out = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            out[name] = obj[()].tobytes()

    with h5py.File(path, "r") as f:
        f.visititems(visit)
    return out
