"""Drives client/python/demlab_client.py against a running demlabd with the FAKE runner
(DEMLAB_SERVER); exit 0 and "python client ok" on success.

    DEMLAB_SERVER=http://127.0.0.1:PORT /usr/bin/python3 python_client_check.py CLIENT_DIR DATA_DIR

Run by ServiceCore.PythonClientSubmitWaitListFetch. DATA_DIR is the daemon's --data directory:
downloads go there, and the integrity checks alter a payload in it (and restore it). The fake
runner's payloads are not HDF5, so datasets are checked by python_client_real_check.py. When a
demlabd binary is found ($DEMLABD, else CLIENT_DIR/../../build/server/demlabd) the last step adds
users to DATA_DIR, which ends quickstart mode, to check Unauthorized and Forbidden.
"""
import datetime
import hashlib
import os
import socket
import subprocess
import sys
import threading
import urllib.parse
import uuid

CLIENT_DIR, DATA_DIR = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
sys.path.insert(0, CLIENT_DIR)
from demlab_client import (Campaign, Client, Conflict, DemlabError, Forbidden,  # noqa: E402
                           IntegrityError, Invalid, Job, JobFailed, JobStatus, NotFound,
                           Result, Unauthorized)

RUN = uuid.uuid4().hex[:8]   # labels of this run, so a reused daemon does not confuse the counts


def spec(seed, label=None):
    """A small valid Series III experiment (the fake runner does not run it)."""
    s = {"schema_version": 1, "series": "III", "seed": seed,
         "assembly": {"generate": {"particles": 64}},
         "loading": {"gamma_max": 0.002, "n": 8, "phi": 0.0,
                     "rate": {"inertial_number": 0.001}},
         "outputs": {"profile_interval": 0.001, "timeseries_interval": 0.0005, "slices": 8}}
    if label:
        s["label"] = label
    return s


def expect(cond, *what):
    """assert that survives python -O and says what was seen."""
    if not cond:
        raise SystemExit("FAILED: " + " ".join(str(w) for w in what))


def raises(cls, fn, *args, **kwargs):
    """Calls fn and returns the exception of class `cls` it must raise."""
    try:
        got = fn(*args, **kwargs)
    except cls as e:
        return e
    raise SystemExit(f"FAILED: {getattr(fn, '__qualname__', fn)} returned {got!r}, "
                     f"expected {cls.__name__}")


def sha256_of(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def check_submit_wait(c):
    """Job handle, idempotency key replay, events, typed status, dedupe of an identical spec."""
    job = c.submit(spec(11), idempotency_key="py-1-" + RUN)
    expect(isinstance(job, Job) and job.id.startswith("j"), job)
    again = c.submit(spec(11), idempotency_key="py-1-" + RUN)
    expect(again == job and again.replayed, "replay", job, again, again.raw)
    events, seen_status = [], []

    def on_event(kind, data):
        events.append((kind, data))
        if kind == "progress" and not seen_status:   # the keep-alive connection is free
            seen_status.append(c.get(job.id).state)

    final = job.wait(timeout=60, on_event=on_event)
    expect(isinstance(final, JobStatus) and final.state == "succeeded", final)
    expect(final.done and final.succeeded and final.raise_for_state() is final, final)
    kinds = [k for k, _ in events]
    expect("progress" in kinds and kinds[-1] == "state", kinds)
    expect(events[-1][1]["state"] == "succeeded", events[-1])
    expect(seen_status and seen_status[0] in ("running", "succeeded"), seen_status)
    expect(final.progress == 1.0 and final.attempts >= 1 and final.owner, final)
    expect(isinstance(final.created_at, datetime.datetime) and final.created_at.tzinfo, final)
    expect(final.index.get("series") == "III" and final.index.get("n") == 8, final.index)
    expect(final.spec and final.spec["seed"] == 11 and final.error is None, final)
    expect(final["state"] == "succeeded" and final.get("error") is None, "dict access")
    dup = c.submit(spec(11))
    expect(dup == job and dup.existing and not dup.replayed, "existing", dup.raw)
    forced = c.submit(spec(11), force=True, priority=3)
    expect(forced != job and not forced.existing, forced)
    expect(forced.wait(timeout=60).succeeded, forced)
    expect(raises(TimeoutError, c.submit(spec(11), force=True).wait, timeout=0.01), "timeout")
    print("ok: submit, idempotency replay, wait with", len(events), "events, typed status")
    return job


def check_list(c):
    """limit caps the total however many pages it takes; filters; page_size."""
    label = "py-list-" + RUN
    jobs = [c.submit(spec(100 + i, label)) for i in range(5)]
    for j in jobs:
        j.wait(timeout=60)
    expect(len(list(c.list_jobs(limit=2))) == 2, "limit=2")
    mine = list(c.list_jobs(limit=3, page_size=1, label=label))
    expect(len(mine) == 3 and len({j.id for j in mine}) == 3, "3 over pages of 1", mine)
    expect(all(isinstance(j, JobStatus) and j.label == label for j in mine), mine)
    every = list(c.list_jobs(label=label, state=["succeeded", "failed"], page_size=2))
    expect({j.id for j in every} == {j.id for j in jobs}, "all 5 over pages of 2", every)
    oldest = next(c.list_jobs(limit=1, label=label, sort="created_at:asc"))
    expect(oldest.id == jobs[0].id, "sort", oldest, jobs[0])
    expect(list(c.list_jobs(limit=0)) == [], "limit=0")
    after = datetime.datetime.now(datetime.timezone.utc) + datetime.timedelta(hours=1)
    expect(list(c.list_jobs(label=label, created_after=after)) == [], "created_after")
    print("ok: list_jobs limit is a cap (2 of", len(list(c.list_jobs(limit=1000))), "jobs)")


def check_errors(c, job):
    """Each refusal raises its own class with the problem's fields."""
    e = raises(NotFound, c.get, "nope")
    expect(e.status == 404 and e.code == "demlab.resource.001" and e.title and e.detail, e)
    expect(isinstance(e, DemlabError) and e.problem["code"] == e.code, e.problem)
    raises(NotFound, c.job("nope").result)
    raises(NotFound, c.campaign, "nope")
    e = raises(Invalid, c.submit, dict(spec(1), series="V"))
    expect(e.status == 422 and e.code.startswith("demlab.validation."), e)
    expect(e.errors and e.errors[0].pointer == "/series" and e.pointer == "/series", e.errors)
    expect(e.errors[0].value == "V" and e.errors[0].detail, e.errors[0])
    e = raises(Invalid, c.submit, {"schema_version": 1, "series": "V"})
    expect({x.pointer for x in e.errors} >= {"/seed", "/series"}, e.errors)
    e = raises(Invalid, lambda: list(c.list_jobs(state="bogus")))
    expect(e.status == 400 and e.code == "demlab.request.004", e)
    e = raises(Invalid, c.submit, spec(12), idempotency_key="py-1-" + RUN)
    expect(e.code == "demlab.resource.005", "key reused with another body", e)
    e = raises(Conflict, job.cancel)
    expect(e.status == 409 and e.code == "demlab.resource.002" and
           e.problem.get("state") == "succeeded", e)
    raises(ValueError, job.data, "/")
    raises(ValueError, job.data, "/timeseries/gamma", rows=(5, 2))
    print("ok: NotFound, Invalid with errors[].pointer, Conflict")


def check_cancel(c):
    """A cancelled job ends cancelled; raise_for_state() turns that into JobFailed."""
    job = c.submit(spec(13), force=True)
    try:
        st = job.cancel()
        expect(st.state in ("cancelled", "cancelling"), st)
    except Conflict:   # the fake job finished first
        pass
    final = job.wait(timeout=60)
    expect(final.state in ("cancelled", "succeeded"), final)
    if final.state == "cancelled":
        e = raises(JobFailed, final.raise_for_state)
        expect(e.job is final, e)
        e = raises(Conflict, job.result)
        expect(e.problem.get("state") == "cancelled", e.problem)
    print("ok: cancel ->", final.state)


def check_fetch(c, job):
    """Streamed download, SHA-256 checked, partial files resumed or restarted."""
    res = job.result()
    expect(isinstance(res, Result) and res.payload.size_bytes > 0, res)
    expect(res.provenance.spec_hash and res.provenance.steps, res.provenance)
    path = os.path.join(DATA_DIR, f"py-{RUN}.h5")
    digest = job.fetch(path, chunk_size=64)
    expect(digest == res.payload.sha256 == sha256_of(path), digest, res.payload)
    expect(os.path.getsize(path) == res.payload.size_bytes, "size")
    expect(not os.path.exists(path + ".partial"), "partial left")
    whole = open(path, "rb").read()
    resumed = os.path.join(DATA_DIR, f"py-{RUN}-resumed.h5")
    with open(resumed + ".partial", "wb") as f:   # an interrupted download's first bytes
        f.write(whole[:100])
    expect(c.fetch(job.id, resumed) == digest and open(resumed, "rb").read() == whole, "resume")
    with open(resumed + ".partial", "wb") as f:   # not this payload's bytes: starts over
        f.write(b"x" * 50)
    expect(c.fetch(job.id, resumed) == digest and open(resumed, "rb").read() == whole, "restart")
    with open(resumed + ".partial", "wb") as f:   # longer than the payload: 416, starts over
        f.write(b"x" * (len(whole) + 10))
    expect(c.fetch(job.id, resumed) == digest and open(resumed, "rb").read() == whole, "416")
    print("ok: fetch streamed,", len(whole), "bytes, SHA-256", digest[:12], "resume")


def check_integrity(c):
    """A payload whose bytes change: the client's own hash catches it while the daemon's cache
    still vouches for the file (same size and mtime), and the daemon's check once it rehashes."""
    job = c.submit(spec(14), force=True)
    job.wait(timeout=60).raise_for_state()
    stored = os.path.join(DATA_DIR, "payloads", job.id + ".h5")
    if not os.path.exists(stored):
        print("skipped: integrity (no", stored + ")")
        return
    good = os.path.join(DATA_DIR, f"py-{RUN}-integrity.h5")
    job.fetch(good)   # the daemon has now verified and cached this size and mtime
    st = os.stat(stored)
    original = open(stored, "rb").read()
    try:
        with open(stored, "r+b") as f:
            f.write(bytes([original[0] ^ 0xFF]))
        os.utime(stored, ns=(st.st_atime_ns, st.st_mtime_ns))
        target = os.path.join(DATA_DIR, f"py-{RUN}-corrupt.h5")
        e = raises(IntegrityError, job.fetch, target)
        expect(e.status == 0 and e.code == "demlab.system.006", e)
        expect(not os.path.exists(target) and not os.path.exists(target + ".partial"), "kept")
        os.utime(stored, None)   # a new mtime: the daemon hashes again and refuses
        e = raises(IntegrityError, job.fetch, target)
        expect(e.status == 500 and e.code == "demlab.system.006", e)
    finally:
        with open(stored, "wb") as f:
            f.write(original)
    expect(job.fetch(target) == job.result().payload.sha256, "restored")
    print("ok: IntegrityError from the client's hash and from the daemon's")


def check_campaign(c):
    """A campaign body gives a Campaign handle with one Job per expanded member."""
    base = spec(21, "py-campaign-" + RUN)
    del base["loading"]["n"]
    body = {"schema_version": 1,
            "campaign": {"name": "py-" + RUN, "base": base, "sweep": {"loading.n": [2, 4, 8]},
                         "mode": "product"}}
    camp = c.submit(body)
    expect(isinstance(camp, Campaign) and len(camp.jobs) == 3, camp, camp.raw)
    finals = camp.wait(timeout=60)
    expect([f.state for f in finals] == ["succeeded"] * 3, finals)
    expect(sorted(f.index["n"] for f in finals) == [2, 4, 8], finals)
    expect(all(f.campaign_id == camp.id for f in finals), finals)
    expect(all(f.campaign_name == "py-" + RUN for f in finals), finals)
    st = camp.status()
    expect(st.done and st.job_count == 3 and st.states.get("succeeded") == 3, st)
    listed = {j.id for j in c.list_jobs(campaign=camp.id)}
    expect(listed == set(camp.job_ids), listed, camp.job_ids)
    print("ok: campaign", camp.id, "of 3 jobs")


class CuttingRelay:
    """A TCP relay to the daemon that cuts the first event stream through it right after its
    `cut_after`-th event, as a broken network would; `last_event_ids` records the Last-Event-ID
    header of each event-stream request, to see how the client resumed."""

    def __init__(self, server, cut_after):
        url = urllib.parse.urlsplit(server)
        self.upstream = (url.hostname, url.port)
        self.cut_after, self.cut = cut_after, False
        self.cut_at_id = None   # the id of the last event relayed before the cut
        self.last_event_ids = []
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.url = "http://127.0.0.1:%d" % self.listener.getsockname()[1]
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                down, _ = self.listener.accept()
            except OSError:
                return
            threading.Thread(target=self._serve, args=(down,), daemon=True).start()

    def _serve(self, down):
        up = socket.create_connection(self.upstream)
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = down.recv(65536)
            if not chunk:
                return
            head += chunk
        up.sendall(head)
        if b"/events" not in head.split(b"\r\n", 1)[0]:
            threading.Thread(target=self._pump, args=(down, up), daemon=True).start()
            return self._pump(up, down)
        lines = head.decode().split("\r\n")
        ids = [ln.split(":", 1)[1].strip() for ln in lines
               if ln.lower().startswith("last-event-id:")]
        self.last_event_ids.append(ids[0] if ids else None)
        if self.cut:
            return self._pump(up, down)
        self.cut = True
        self._relay_until_cut(up, down)

    def _relay_until_cut(self, up, down):
        buf, sent = b"", 0
        while True:
            chunk = up.recv(65536)
            if not chunk:
                break
            buf += chunk
            cut = self._cut_point(buf)
            down.sendall(buf[sent:cut if cut is not None else len(buf)])
            sent = cut if cut is not None else len(buf)
            if cut is not None:
                break
        for s in (down, up):
            s.close()

    def _cut_point(self, buf):
        """The offset just past the frame of the `cut_after`-th event, once it has arrived."""
        pos = 0
        for _ in range(self.cut_after):
            pos = buf.find(b"\nid: ", pos)
            if pos < 0:
                return None
            pos += 1
        end = buf.find(b"\n\n", pos)
        if end < 0:
            return None
        self.cut_at_id = buf[pos + 4:buf.index(b"\n", pos)].decode()
        return end + 2

    @staticmethod
    def _pump(src, dst):
        try:
            for chunk in iter(lambda: src.recv(65536), b""):
                dst.sendall(chunk)
        except OSError:
            pass
        for s in (src, dst):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def close(self):
        self.listener.close()


def check_resume_events(c):
    """An event stream cut after 3 events: wait() reconnects with Last-Event-ID and its
    on_event sees every event once, in order."""
    relay = CuttingRelay(c.server, cut_after=3)
    try:
        with Client(relay.url) as via:
            job = via.submit(spec(41), force=True)
            events = []
            final = job.wait(timeout=60, on_event=lambda kind, data: events.append((kind, data)))
    finally:
        relay.close()
    expect(final.succeeded, final)
    expect(relay.last_event_ids == [None, relay.cut_at_id], "Last-Event-ID sent:",
           relay.last_event_ids, "cut after id", relay.cut_at_id)
    states = [d["state"] for k, d in events if k == "state"]
    progress = [d["progress"] for k, d in events if k == "progress"]
    expect(states == ["queued", "running", "succeeded"], "states once each:", states)
    expect(progress == sorted(set(progress)) and progress[-1] == 1.0, "progress:", progress)
    print("ok: event stream cut after 3 events, resumed from Last-Event-ID",
          relay.cut_at_id + ",", len(events), "events once each")


def check_connection(c):
    """Every call so far used one keep-alive connection; a dropped one is reopened once."""
    expect(c.connects == 1, "connections opened:", c.connects)
    c._conn.sock.shutdown(socket.SHUT_RDWR)   # as when the daemon closes an idle connection
    expect(c.health()["status"] == "ok", "after a drop")
    expect(c.connects == 2, "reconnected:", c.connects)
    c.close()
    expect(c.health()["status"] == "ok" and c.connects == 3, "usable after close")
    print("ok: one connection reused, reconnected once after a drop")


def demlabd_binary():
    for p in (os.environ.get("DEMLABD"),
              os.path.join(CLIENT_DIR, "..", "..", "build", "server", "demlabd")):
        if p and os.access(p, os.X_OK):
            return p
    return None


def add_user(demlabd, name):
    """The new user's token: `user add` prints it alone on stdout (the rest goes to stderr)."""
    out = subprocess.run([demlabd, "--data", DATA_DIR, "user", "add", name], check=True,
                         capture_output=True, text=True).stdout.split()
    expect(len(out) == 1, "user add printed", out)
    return out[0]


def check_auth(job):
    """Last: adding users ends quickstart mode on this daemon."""
    demlabd = demlabd_binary()
    if not demlabd:
        print("skipped: Unauthorized/Forbidden (no demlabd binary; set DEMLABD)")
        return
    alice, bob = add_user(demlabd, "py-alice-" + RUN), add_user(demlabd, "py-bob-" + RUN)
    server = os.environ.get("DEMLAB_SERVER")
    with Client(server, token="") as anon:
        e = raises(Unauthorized, anon.get, job.id)
        expect(e.status == 401 and e.code == "demlab.auth.001", e)
    with Client(server, token="not-a-token") as wrong:
        e = raises(Unauthorized, wrong.get, job.id)
        expect(e.code == "demlab.auth.002", e)
    with Client(server, token=alice) as a, Client(server, token=bob) as b:
        mine = a.submit(spec(31), force=True)
        expect(mine.wait(timeout=60).owner == "py-alice-" + RUN, "owner")
        e = raises(Forbidden, b.cancel, mine.id)
        expect(isinstance(e, Unauthorized) and e.status == 403 and
               e.code == "demlab.auth.003", e)
        expect(b.get(mine.id).succeeded, "lab visibility")
    print("ok: Unauthorized (401) and Forbidden (403)")


def main():
    with Client() as c:
        expect(c.health()["status"] == "ok", "health")
        job = check_submit_wait(c)
        check_list(c)
        check_errors(c, job)
        check_cancel(c)
        check_fetch(c, job)
        check_integrity(c)
        check_campaign(c)
        check_resume_events(c)
        check_connection(c)
    check_auth(job)
    print("python client ok")


if __name__ == "__main__":
    main()
