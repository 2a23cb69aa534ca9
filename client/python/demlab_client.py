"""Python client of demlabd, the demlab DEM simulation service (standard library only).

    from demlab_client import Client, Invalid

    with Client() as c:            # $DEMLAB_SERVER / $DEMLAB_TOKEN, else http://127.0.0.1:8080
        job = c.submit(spec)                         # a Job handle
        status = job.wait(timeout=600)               # follows the event stream: a JobStatus
        status.raise_for_state()                     # JobFailed unless it succeeded
        sigma21 = job.data("/timeseries/sigma21")    # numpy array (nested lists without numpy)
        job.fetch("run.h5")                          # streamed, SHA-256 checked, then renamed

Every refusal raises a DemlabError subclass named after what went wrong (NotFound, Invalid,
Conflict, Unauthorized, ...) carrying the RFC 9457 problem's fields. One Client keeps one
keep-alive connection. The HTTP API is docs/api.md; the tutorial is docs/python-client.md.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import http.client
import json
import os
import re
import socket
import threading
import time
import urllib.parse
import uuid
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Tuple

__version__ = "0.1.0"
__all__ = [
    "Client", "Job", "Campaign", "JobStatus", "JobError", "Result", "Payload", "Provenance",
    "DatasetInfo", "Dataset", "CampaignStatus", "FieldError", "DemlabError", "ConnectionFailed",
    "Invalid", "Unauthorized", "Forbidden", "NotFound", "Conflict", "Gone", "TooManyRequests",
    "QuotaExceeded", "ServerError", "IntegrityError", "Unavailable", "JobFailed", "FINAL_STATES",
]

FINAL_STATES = ("succeeded", "failed", "cancelled")
DEFAULT_SERVER = "http://127.0.0.1:8080"
CHUNK_SIZE = 1 << 20          # payload bytes read and hashed at a time: memory stays flat
SSE_READ_TIMEOUT = 60.0       # the daemon comments every 15 s; silence this long is a dead stream
SSE_MAX_FAILURES = 3          # event-stream connections in a row that fail before polling instead


# ---------------------------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------------------------

class DemlabError(Exception):
    """Base of every error this module raises, so one `except DemlabError` catches them all.

    `status` is the HTTP status (0 when there was no reply), `code` the stable problem code of
    proto/problems.md, `title` and `detail` its texts, `problem` the whole RFC 9457 document,
    `retry_after` the seconds of a Retry-After header (429, 503), else None.
    """

    def __init__(self, status=0, code="", detail="", problem=None, title="", retry_after=None):
        self.problem = dict(problem or {})
        self.status, self.code, self.detail = status, code, detail
        self.title = title or self.problem.get("title", "")
        self.instance = self.problem.get("instance")
        self.retry_after = retry_after
        self._read_problem(self.problem)
        super().__init__(self._message())

    def _read_problem(self, problem):
        """Hook for subclasses that expose more of the problem (Invalid's errors)."""

    def _message(self):
        head = f"{self.status} {self.code}" if self.status else self.code
        return f"{head}: {self.detail or self.title}".strip(": ")


class ConnectionFailed(DemlabError):
    """The daemon could not be reached or the connection broke (status 0, code "connection")."""


@dataclass
class FieldError:
    """One problem found in a request: where (`pointer`, RFC 6901 into the body) and why."""
    pointer: str
    detail: str
    code: str = ""
    title: str = ""
    value: Any = None
    allowed: Any = None
    experiment_index: Optional[int] = None   # for a campaign: the expanded member at fault
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def from_json(cls, d):
        """Builds it from one entry of a problem's `errors` list."""
        return cls(pointer=d.get("pointer", ""), detail=d.get("detail", ""),
                   code=d.get("code", ""), title=d.get("title", ""), value=d.get("value"),
                   allowed=d.get("allowed"), experiment_index=d.get("experiment_index"), raw=d)


class Invalid(DemlabError):
    """400 or 422: the spec, a query parameter or a cursor is not acceptable.

    `errors` lists every problem the daemon found (FieldError: pointer, detail, code, ...), so a
    spec can be fixed in one round; `pointer` is the first one's.
    """

    def _read_problem(self, problem):
        found = problem.get("errors") or []
        self.errors = [FieldError.from_json(e) for e in found if isinstance(e, dict)]
        self.pointer = self.errors[0].pointer if self.errors else problem.get("pointer")

    def _message(self):
        more = f" (+{len(self.errors) - 1} more)" if len(self.errors) > 1 else ""
        return super()._message() + more


class Unauthorized(DemlabError):
    """401: no bearer token, or one the daemon does not know (revoked, mistyped)."""


class Forbidden(Unauthorized):
    """403: the token is valid but the job is another user's (a subclass of Unauthorized, so
    one `except Unauthorized` handles every refusal of credentials)."""


class NotFound(DemlabError):
    """404: no such job, campaign or dataset, or one this user may not see."""


class Conflict(DemlabError):
    """409: the request does not fit the job's state (cancel a finished job, ask for the result
    of an unfinished one, pin a purged one)."""


class Gone(DemlabError):
    """410: the payload existed but the retention policy deleted it (the summary remains)."""


class TooManyRequests(DemlabError):
    """429: slow down; `retry_after` says for how long when the daemon knows."""


class QuotaExceeded(TooManyRequests):
    """429 demlab.limits.005: the user's queued-jobs or stored-bytes quota is used up."""


class ServerError(DemlabError):
    """5xx: the daemon failed (details only in its log); usually worth reporting."""


class IntegrityError(ServerError):
    """A payload's SHA-256 does not match the catalog's, on the daemon (500
    demlab.system.006) or after a download (status 0); nothing was written under the name."""


class Unavailable(ServerError):
    """503: the daemon is draining, its queue is full or it has too many connections; retry
    after `retry_after` seconds."""


class JobFailed(DemlabError):
    """Raised by JobStatus.raise_for_state() for a job that ended failed or cancelled: `job` is
    its JobStatus; `code` and `detail` are the job's error (status 0: not an HTTP refusal)."""

    def __init__(self, job):
        self.job = job
        err = job.error
        code = err.code if err else ""
        detail = f"job {job.id} {job.state}" + (f": {err.message}" if err and err.message else "")
        super().__init__(0, code, detail, err.raw if err else {})


_ERROR_BY_CODE = {"demlab.limits.005": QuotaExceeded, "demlab.system.006": IntegrityError}
_ERROR_BY_STATUS = {400: Invalid, 401: Unauthorized, 403: Forbidden, 404: NotFound,
                    409: Conflict, 410: Gone, 422: Invalid, 429: TooManyRequests,
                    503: Unavailable}


def _error_for(status, body, headers):
    """The exception for an error reply: chosen by problem code first (a quota is a 429 with
    its own class), then by status; a body that is no problem document is kept in `detail`."""
    text = body.decode("utf-8", "replace")
    try:
        problem = json.loads(text)
    except ValueError:
        problem = None
    if not isinstance(problem, dict):
        problem = {"status": status, "detail": text[:500]}
    code = problem.get("code", "")
    cls = _ERROR_BY_CODE.get(code) or _ERROR_BY_STATUS.get(status)
    if cls is None:
        cls = ServerError if status >= 500 else DemlabError
    return cls(status, code, problem.get("detail", ""), problem, title=problem.get("title", ""),
               retry_after=_retry_after(headers))


def _retry_after(headers):
    value = headers.get("Retry-After") if headers is not None else None
    try:
        return float(value) if value is not None else None
    except ValueError:   # an HTTP date: the daemon never sends one
        return None


# ---------------------------------------------------------------------------------------------
# Typed replies
# ---------------------------------------------------------------------------------------------

class _RawAccess:
    """Scripts written for the dict-returning client indexed replies (`job["state"]`); the typed
    objects answer such lookups from `raw`, the reply as received, so those scripts keep working.
    New code should use the attributes."""

    def __getitem__(self, key):
        return self.raw[key]

    def get(self, key, default=None):
        """dict.get on the reply as received (compatibility with the dict-returning client)."""
        return self.raw.get(key, default)


def _time(value):
    """An RFC 3339 time of the daemon as an aware datetime (None stays None). Python before 3.11
    parses neither "Z" nor every fraction length, hence the normalisation."""
    if not value:
        return None
    m = re.match(r"^(.*T\d\d:\d\d:\d\d)(\.\d+)?(Z|[+-]\d\d:\d\d)?$", value)
    if not m:
        return None
    frac = (m.group(2) or ".0")[:7].ljust(7, "0")
    zone = m.group(3) or "Z"
    try:
        return _dt.datetime.fromisoformat(m.group(1) + frac + ("+00:00" if zone == "Z" else zone))
    except ValueError:
        return None


@dataclass
class JobError:
    """Why a job failed: `code` (proto/problems.md), `kind` (user, numerics, system), `message`."""
    code: str
    kind: str = ""
    message: str = ""
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def from_json(cls, d):
        """Builds it from a job's `error` object (None when the job has none)."""
        if not isinstance(d, dict):
            return None
        return cls(d.get("code", ""), d.get("kind", ""), d.get("message", ""), d)


@dataclass
class JobStatus(_RawAccess):
    """A job as the daemon last reported it (GET /v1/jobs/{id} or one listing entry).

    `index` holds the spec's searchable fields (series, n, phi, gamma_o, condition, seed,
    label); `spec` is the canonical spec, present from get() and wait() but not in listings.
    """
    id: str
    state: str
    owner: str = ""
    progress: float = 0.0
    strain: Optional[float] = None
    eta_s: Optional[float] = None
    step: Optional[int] = None
    planned_steps: Optional[int] = None
    stage: Optional[str] = None
    attempts: int = 0
    priority: int = 0
    created_at: Optional[_dt.datetime] = None
    started_at: Optional[_dt.datetime] = None
    finished_at: Optional[_dt.datetime] = None
    campaign_id: Optional[str] = None
    campaign_name: Optional[str] = None
    index: Dict[str, Any] = field(default_factory=dict)
    error: Optional[JobError] = None
    pinned: bool = False
    purged_at: Optional[_dt.datetime] = None
    spec: Optional[Dict[str, Any]] = field(default=None, repr=False)
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def from_json(cls, d):
        """Builds it from the daemon's job object."""
        return cls(
            id=d["id"], state=d.get("state", ""), owner=d.get("owner", ""),
            progress=d.get("progress") or 0.0, strain=d.get("strain"), eta_s=d.get("eta_s"),
            step=d.get("step"), planned_steps=d.get("planned_steps"), stage=d.get("stage"),
            attempts=d.get("attempts") or 0, priority=d.get("priority") or 0,
            created_at=_time(d.get("created_at")), started_at=_time(d.get("started_at")),
            finished_at=_time(d.get("finished_at")), campaign_id=d.get("campaign_id"),
            campaign_name=d.get("campaign_name"),
            index=dict(d.get("index") or {}), error=JobError.from_json(d.get("error")),
            pinned=bool(d.get("pinned")), purged_at=_time(d.get("purged_at")),
            spec=d.get("spec"), raw=d)

    @property
    def done(self):
        """True once the job is final (succeeded, failed or cancelled): it will not change."""
        return self.state in FINAL_STATES

    @property
    def succeeded(self):
        """True when the job succeeded, i.e. it has a result and a payload."""
        return self.state == "succeeded"

    @property
    def label(self):
        """The spec's label (None without one), the usual handle for finding a run again."""
        return self.index.get("label")

    def raise_for_state(self):
        """Returns self if the job succeeded, raises JobFailed if it failed or was cancelled,
        so `job.wait().raise_for_state()` stops a script at a failed run. A job still running
        is returned as is."""
        if self.state in ("failed", "cancelled"):
            raise JobFailed(self)
        return self


@dataclass
class Payload:
    """The HDF5 payload of a result: its SHA-256 and size as the catalog holds them."""
    sha256: str
    size_bytes: int
    href: str = ""
    purged_at: Optional[_dt.datetime] = None


@dataclass
class Provenance:
    """What produced a result, for the methods section and for reproducing it."""
    code_version: str = ""
    spec_hash: str = ""
    seed: Optional[int] = None
    wall_time_s: Optional[float] = None
    steps: Optional[int] = None
    attempts: Optional[int] = None


@dataclass
class Result(_RawAccess):
    """GET /v1/results/{id}: the summary metrics, the payload's hash and size, provenance."""
    job_id: str
    summary: Dict[str, Any]
    payload: Payload
    provenance: Provenance
    spec: Optional[Dict[str, Any]] = field(default=None, repr=False)
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def from_json(cls, d):
        """Builds it from the daemon's result object."""
        p, v = d.get("payload") or {}, d.get("provenance") or {}
        return cls(
            job_id=d.get("job_id", ""), summary=d.get("summary") or {},
            payload=Payload(p.get("sha256", ""), p.get("size_bytes") or 0, p.get("href", ""),
                            _time(p.get("purged_at"))),
            provenance=Provenance(v.get("code_version", ""), v.get("spec_hash", ""),
                                  v.get("seed"), v.get("wall_time_s"), v.get("steps"),
                                  v.get("attempts")),
            spec=d.get("spec"), raw=d)


@dataclass
class DatasetInfo(_RawAccess):
    """One dataset of a payload's listing; `path` is h5py's absolute form ("/timeseries/gamma")."""
    path: str
    dims: Tuple[int, ...]
    dtype: str = ""
    units: str = ""
    description: str = ""
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def from_json(cls, d):
        """Builds it from one entry of GET /v1/results/{id}/data."""
        return cls(d.get("path", ""), tuple(d.get("dims") or ()), d.get("dtype", ""),
                   d.get("units", ""), d.get("description", ""), d)

    @property
    def shape(self):
        """The dims under h5py's and numpy's name."""
        return self.dims


@dataclass
class Dataset(_RawAccess):
    """A dataset or a slice of it, as served by GET /v1/results/{id}/data/{path}.

    `values` is a numpy array of the slice's shape when numpy imports, else nested lists
    (non-finite numbers arrive as None, NaN in numpy); `dims` is the whole dataset's shape,
    `rows`/`cols` the half-open ranges served; `raw` is the JSON as received.
    """
    path: str
    dims: Tuple[int, ...]
    rows: Tuple[int, int]
    cols: Tuple[int, int]
    dtype: str
    units: str
    description: str
    values: Any = field(repr=False)
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def from_json(cls, d):
        """Builds it from the daemon's dataset reply, converting `data` to an array."""
        dims = tuple(d.get("dims") or ())
        return cls("/" + d.get("dataset", "").lstrip("/"), dims, tuple(d.get("rows") or (0, 0)),
                   tuple(d.get("cols") or (0, 0)), d.get("dtype", ""), d.get("units", ""),
                   d.get("description", ""), _values(d.get("data"), dims, d.get("dtype")), d)


@dataclass
class CampaignStatus(_RawAccess):
    """GET /v1/campaigns/{id}: its jobs counted by state, and whether all are final (`done`)."""
    id: str
    name: str = ""
    owner: str = ""
    job_count: int = 0
    states: Dict[str, int] = field(default_factory=dict)
    done: bool = False
    created_at: Optional[_dt.datetime] = None
    campaign: Dict[str, Any] = field(default_factory=dict, repr=False)
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def from_json(cls, d):
        """Builds it from the daemon's campaign object."""
        return cls(d["id"], d.get("name", ""), d.get("owner", ""), d.get("job_count") or 0,
                   dict(d.get("states") or {}), bool(d.get("done")), _time(d.get("created_at")),
                   d.get("campaign") or {}, d)


_NUMPY = []   # [module or None] once looked up: the import is tried once, and only when needed


def _numpy():
    if not _NUMPY:
        try:
            import numpy
            _NUMPY.append(numpy)
        except ImportError:
            _NUMPY.append(None)
    return _NUMPY[0]


def _values(data, dims, dtype):
    """The JSON `data` as a numpy array of the slice's shape (a scalar dataset comes as [v]),
    or unchanged without numpy. An integer dtype holding a null falls back to float."""
    np = _numpy()
    if np is None or data is None:
        return data
    try:
        arr = np.asarray(data, dtype=dtype or None)
    except (TypeError, ValueError):
        arr = np.asarray(data, dtype=float)
    return arr.reshape(()) if not dims and arr.size == 1 else arr


# ---------------------------------------------------------------------------------------------
# Handles
# ---------------------------------------------------------------------------------------------

class Job(_RawAccess):
    """A handle on one job: what `submit` returns and `Client.job(id)` makes.

    It holds only the id (and the submission reply in `raw`); every method asks the daemon.
    `existing` is True when the daemon answered with an identical experiment that had already
    succeeded instead of queueing a new one; `replayed` when the reply replays an earlier
    submission with the same Idempotency-Key.
    """

    def __init__(self, client, job_id, raw=None, replayed=False):
        self.client, self.id = client, job_id
        self.raw = raw if raw is not None else {"id": job_id}
        self.replayed = replayed

    @property
    def existing(self):
        """True when submit found this identical experiment already succeeded (200, no rerun)."""
        return bool(self.raw.get("existing"))

    def status(self):
        """The job now (JobStatus): state, progress, strain, ETA, attempts, error, spec."""
        return self.client.get(self.id)

    def wait(self, timeout=None, on_event=None, poll_interval=1.0):
        """Blocks until the job is final and returns its JobStatus; see Client.wait."""
        return self.client.wait(self.id, timeout=timeout, on_event=on_event,
                                poll_interval=poll_interval)

    def cancel(self):
        """Asks the daemon to stop the job; returns the JobStatus (cancelled or cancelling)."""
        return self.client.cancel(self.id)

    def result(self):
        """The Result of the succeeded job; Conflict while it is not (yet) succeeded."""
        return self.client.result(self.id)

    def datasets(self):
        """The payload's datasets (DatasetInfo: path, dims, dtype, units, description)."""
        return self.client.datasets(self.id)

    def dataset(self, path, rows=None, cols=None):
        """A dataset or slice with its units and description (Dataset); see Client.dataset."""
        return self.client.dataset(self.id, path, rows=rows, cols=cols)

    def data(self, path, rows=None, cols=None):
        """A dataset or slice as a numpy array (nested lists without numpy); see Client.data."""
        return self.client.data(self.id, path, rows=rows, cols=cols)

    def fetch(self, path, chunk_size=CHUNK_SIZE, resume=True):
        """Streams the HDF5 payload to `path`, SHA-256 checked; see Client.fetch."""
        return self.client.fetch(self.id, path, chunk_size=chunk_size, resume=resume)

    def __repr__(self):
        return f"Job({self.id!r})"

    def __eq__(self, other):
        return isinstance(other, Job) and other.id == self.id

    def __hash__(self):
        return hash(self.id)


class Campaign(_RawAccess):
    """A handle on a submitted campaign: `id`, `job_ids` and `jobs` (Job handles, in the order
    of the expanded sweep); `raw` is the submission reply."""

    def __init__(self, client, campaign_id, job_ids, raw=None):
        self.client, self.id = client, campaign_id
        self.job_ids = list(job_ids)
        self.jobs = [Job(client, j) for j in self.job_ids]
        self.raw = raw if raw is not None else {"id": campaign_id, "job_ids": self.job_ids}

    def status(self):
        """The campaign now (CampaignStatus): jobs counted by state, `done`."""
        return self.client.campaign(self.id)

    def wait(self, timeout=None, on_event=None, poll_interval=1.0):
        """Waits for every job (`timeout` for all together) and returns their JobStatus list,
        in the order of `jobs`. `on_event(type, data)` sees every job's events (data has
        "job_id")."""
        deadline = _deadline(timeout)
        return [j.wait(timeout=_left(deadline), on_event=on_event, poll_interval=poll_interval)
                for j in self.jobs]

    def analysis(self):
        """The paper's analyses over the campaign's succeeded payloads (a dict, per series)."""
        return self.client.campaign_analysis(self.id)

    def __repr__(self):
        return f"Campaign({self.id!r}, {len(self.job_ids)} jobs)"


def _deadline(timeout):
    return None if timeout is None else time.monotonic() + timeout


def _left(deadline):
    return None if deadline is None else max(0.0, deadline - time.monotonic())


# ---------------------------------------------------------------------------------------------
# Connection plumbing
# ---------------------------------------------------------------------------------------------

class _Counted:
    """Counts TCP connects, so tests and users can see that one connection is reused."""
    connects = 0

    def connect(self):
        super().connect()
        self.connects += 1


class _HTTPConnection(_Counted, http.client.HTTPConnection):
    pass


if hasattr(http.client, "HTTPSConnection"):   # absent when Python was built without ssl
    class _HTTPSConnection(_Counted, http.client.HTTPSConnection):
        pass


# A keep-alive connection the daemon closed while idle fails like this on its next use.
_DROPPED = (ConnectionResetError, BrokenPipeError, ConnectionAbortedError,
            http.client.RemoteDisconnected)


def _config_file():
    """`key = value` lines of the CLI's config file ($XDG_CONFIG_HOME/demlab/config, else
    ~/.config/demlab/config), so Python and `demlab` find the same server and token."""
    xdg = os.environ.get("XDG_CONFIG_HOME")
    home = os.environ.get("HOME")
    path = os.path.join(xdg, "demlab", "config") if xdg else (
        os.path.join(home, ".config", "demlab", "config") if home else "")
    out = {}
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                key, eq, value = line.split("#", 1)[0].partition("=")
                if eq:
                    out[key.strip(" \t\"")] = value.strip(" \t\"\r\n")
    except OSError:
        pass
    return out


def _quote(segment):
    return urllib.parse.quote(str(segment), safe="")


def _dataset_path(path):
    """h5py's absolute form "/timeseries/sigma21" and the relative one both work."""
    parts = [p for p in str(path).split("/") if p]
    if not parts:
        raise ValueError(f"empty dataset path {path!r}")
    return "/".join(_quote(p) for p in parts)


def _range(value, name):
    """A half-open (begin, end) pair or slice(begin, end) as the daemon's "a:b"."""
    if isinstance(value, slice):
        if value.step not in (None, 1) or value.stop is None:
            raise ValueError(f"{name}: give slice(begin, end) with an end and no step")
        value = (value.start or 0, value.stop)
    try:
        begin, end = (int(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be (begin, end) or slice(begin, end), not {value!r}")
    if not 0 <= begin < end:
        raise ValueError(f"{name}: need 0 <= begin < end, got {begin}:{end}")
    return f"{begin}:{end}"


def _filter_value(value):
    """A list filter (state=["queued", "running"]) becomes the comma list the API takes; a
    datetime an RFC 3339 time; a bool true/false."""
    if isinstance(value, (list, tuple, set)):
        return ",".join(_filter_value(v) for v in value)
    if isinstance(value, _dt.datetime):
        if value.tzinfo is None:
            value = value.replace(tzinfo=_dt.timezone.utc)
        return value.astimezone(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _with_query(path, query):
    query = {k: v for k, v in query.items() if v is not None}
    return path + ("?" + urllib.parse.urlencode(query) if query else "")


# ---------------------------------------------------------------------------------------------
# Client
# ---------------------------------------------------------------------------------------------

class Client:
    """A connection to one demlabd; use it as `with Client(...) as c:`.

    `server` defaults to $DEMLAB_SERVER, then the `server` of the CLI's config file, then
    http://127.0.0.1:8080; `token` (a bearer token from `demlabd user add`) to $DEMLAB_TOKEN,
    then the config file's `token`, else none (quickstart mode). `timeout` bounds connecting
    and every read, in seconds. An https:// server is verified against the system's CAs, or
    `cafile`, or a ready `ssl_context`.

    One keep-alive connection serves every request (a lock makes sharing it between threads
    safe, one request at a time); a connection the daemon closed while idle is reopened once,
    transparently. Refusals raise DemlabError subclasses (NotFound, Invalid, ...).
    """

    def __init__(self, server=None, token=None, timeout=30.0, cafile=None, ssl_context=None):
        conf = _config_file()
        self.server = (server or os.environ.get("DEMLAB_SERVER") or conf.get("server")
                       or DEFAULT_SERVER).rstrip("/")
        if token is None:
            token = os.environ.get("DEMLAB_TOKEN") or conf.get("token", "")
        self.token = token
        self.timeout = timeout
        self._cafile, self._ssl_context = cafile, ssl_context
        url = urllib.parse.urlsplit(self.server)
        if url.scheme not in ("http", "https") or not url.hostname:
            raise ValueError(f"server must be http://host[:port] or https://..., "
                             f"not {self.server!r}")
        self._url = url
        self._prefix = url.path.rstrip("/")
        self._lock = threading.RLock()
        self._conn = self._new_connection(timeout)

    # -- lifetime -------------------------------------------------------------------------
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Closes the connection. Idempotent; a closed Client reconnects if used again."""
        with self._lock:
            self._conn.close()

    @property
    def connects(self):
        """How many times the persistent connection was opened (1 while it is being reused);
        the event streams of wait() use connections of their own and are not counted."""
        return self._conn.connects

    def __repr__(self):
        return f"Client({self.server!r})"

    # -- plumbing -------------------------------------------------------------------------
    def _new_connection(self, timeout):
        """An unconnected connection to the server: the one place that knows the scheme."""
        host, port = self._url.hostname, self._url.port
        if self._url.scheme == "https":
            import ssl
            ctx = self._ssl_context or ssl.create_default_context(cafile=self._cafile)
            return _HTTPSConnection(host, port, timeout=timeout, context=ctx)
        return _HTTPConnection(host, port, timeout=timeout)

    def _headers(self, accept="application/json"):
        h = {"Accept": accept, "User-Agent": f"demlab-client/{__version__}"}
        if self.token:
            h["Authorization"] = "Bearer " + self.token
        return h

    def _transport_error(self, exc):
        return ConnectionFailed(0, "connection", f"{self.server}: {str(exc) or type(exc).__name__}")

    def _exchange(self, method, path, body=None, headers=None):
        """Sends one request on the persistent connection; returns the response, unread.

        A keep-alive connection the daemon closed while idle (--idle-timeout-ms) fails on its
        next use before any reply: that failure reopens the connection and sends again, once.
        Resending is safe for every request this client makes: GET and DELETE are idempotent
        and submit always carries an Idempotency-Key. Callers hold self._lock.
        """
        h = self._headers()
        h.update(headers or {})
        for attempt in (1, 2):
            reused = self._conn.sock is not None
            try:
                self._conn.request(method, self._prefix + path, body=body, headers=h)
                return self._conn.getresponse()
            except _DROPPED as e:
                self._conn.close()
                if attempt == 1 and reused:
                    continue
                raise self._transport_error(e) from None
            except (OSError, http.client.HTTPException) as e:
                self._conn.close()
                raise self._transport_error(e) from None
        raise AssertionError("unreachable")

    def _call(self, method, path, body=None, headers=None):
        """One request with a JSON reply: (parsed body, response). Error replies raise."""
        data = None
        if body is not None:
            data = body if isinstance(body, bytes) else json.dumps(body).encode()
            headers = dict(headers or {}, **{"Content-Type": "application/json"})
        with self._lock:
            resp = self._exchange(method, path, data, headers)
            try:
                raw = resp.read()
            except (OSError, http.client.HTTPException) as e:
                self._conn.close()
                raise self._transport_error(e) from None
        if resp.status >= 400:
            raise _error_for(resp.status, raw, resp.headers)
        return (json.loads(raw) if raw else None), resp

    def _json(self, method, path, body=None, headers=None):
        return self._call(method, path, body, headers)[0]

    # -- jobs -----------------------------------------------------------------------------
    def submit(self, spec, force=False, priority=0, idempotency_key=None):
        """Submits an experiment, or a campaign (a body with top-level "campaign").

        Returns a Job handle, or a Campaign handle for a campaign. `spec` is a dict or JSON
        text. An identical experiment that already succeeded is not rerun: its Job comes back
        with `existing` True, unless `force`. `priority` is -10..10. The same
        `idempotency_key` with the same spec returns the first submission's reply (`replayed`)
        instead of a second job, so a retried script cannot queue twice; without one a random
        key is sent, which makes the client's own resend after a dropped connection safe.
        """
        body = spec.encode() if isinstance(spec, str) else spec
        query = {"force": "true" if force else None,
                 "priority": str(priority) if priority else None}
        key = idempotency_key or "demlab-client-" + uuid.uuid4().hex
        reply, resp = self._call("POST", _with_query("/v1/jobs", query), body,
                                 {"Idempotency-Key": key})
        replayed = resp.getheader("Idempotent-Replayed", "").lower() == "true"
        if "job_ids" in reply:
            return Campaign(self, reply["id"], reply["job_ids"], reply)
        return Job(self, reply["id"], reply, replayed=replayed)

    def job(self, job_id):
        """A Job handle for a job submitted earlier (no request is made)."""
        return Job(self, job_id)

    def get(self, job_id):
        """The job now (JobStatus), with the canonical spec it runs."""
        return JobStatus.from_json(self._json("GET", "/v1/jobs/" + _quote(job_id)))

    def cancel(self, job_id):
        """Cancels the job; returns its JobStatus: cancelled (it was queued) or cancelling (it
        was running and stops at its next checkpoint). Conflict if it is already final,
        Forbidden if it is another user's."""
        return JobStatus.from_json(self._json("DELETE", "/v1/jobs/" + _quote(job_id)))

    def list_jobs(self, limit=None, page_size=None, **filters):
        """Yields at most `limit` jobs (JobStatus; all of them when None), newest first.

        Filters: state (a name or a list), owner, series, n, phi, gamma_o, condition,
        campaign, label, created_after, created_before (datetimes or RFC 3339), sort
        ("created_at:asc"). Pages of `page_size` (1..1000, default min(limit, 1000)) are
        fetched as the iteration needs them, following the daemon's cursors, and never more
        than `limit` jobs are asked for.
        """
        if limit is not None and limit <= 0:
            return
        size = min(page_size or limit or 200, 1000)
        query = {k: _filter_value(v) for k, v in filters.items() if v is not None}
        left = limit
        while True:
            query["limit"] = str(size if left is None else min(size, left))
            page = self._json("GET", _with_query("/v1/jobs", query))
            for item in page.get("items", []):
                yield JobStatus.from_json(item)
                if left is not None:
                    left -= 1
                    if left == 0:
                        return
            query["cursor"] = page.get("next_cursor")
            if not query["cursor"]:
                return

    def wait(self, job_id, timeout=None, use_sse=True, on_event=None, poll_interval=1.0):
        """Blocks until the job is final and returns its JobStatus (check `.state`, or call
        `.raise_for_state()`).

        Follows the job's event stream, reconnecting with Last-Event-ID when it drops, so no
        event is missed or repeated; after SSE_MAX_FAILURES broken streams in a row (a proxy
        that buffers them, say), or with use_sse=False, polls every `poll_interval` s.
        `on_event(type, data)` sees each event ("state", "progress", ...; data is its JSON
        object). `timeout` (s) raises TimeoutError when the job is still not final by then.
        """
        deadline = _deadline(timeout)
        stream = _EventStream(self, job_id, on_event) if use_sse else None
        while True:
            if stream is not None and stream.usable:
                stream.follow(deadline)
            status = self.get(job_id)
            if status.done:
                if on_event is not None and stream is not None and stream.missed_end():
                    stream.follow(deadline)   # the events after a drop, up to the final state
                return status
            left = _left(deadline)
            if left == 0:
                raise TimeoutError(f"job {job_id} still {status.state} after {timeout} s")
            if stream is None or not stream.usable:
                time.sleep(poll_interval if left is None else min(poll_interval, left))
            else:
                stream.pause(left)

    # -- campaigns ------------------------------------------------------------------------
    def campaign(self, campaign_id):
        """The campaign now (CampaignStatus): its jobs counted by state, `done`."""
        return CampaignStatus.from_json(self._json("GET", "/v1/campaigns/" + _quote(campaign_id)))

    def campaign_analysis(self, campaign_id):
        """The paper's analyses over the campaign's finished payloads (GET .../analysis): per
        series present, e.g. ["series_iii"]["rotation_ratio"] = {"mean", "se", "n"}."""
        return self._json("GET", "/v1/campaigns/" + _quote(campaign_id) + "/analysis")

    # -- results --------------------------------------------------------------------------
    def result(self, job_id):
        """The Result of a succeeded job: summary, payload sha256 and size, provenance.
        Conflict while the job is not succeeded."""
        return Result.from_json(self._json("GET", "/v1/results/" + _quote(job_id)))

    def datasets(self, job_id):
        """Every dataset of the job's payload (DatasetInfo: path, dims, dtype, units, ...)."""
        body = self._json("GET", f"/v1/results/{_quote(job_id)}/data")
        return [DatasetInfo.from_json(d) for d in body.get("datasets", [])]

    def dataset(self, job_id, path, rows=None, cols=None):
        """A dataset or a slice of it without downloading the payload (Dataset: values, dims,
        units, description, raw).

        `path` as h5py names it ("/timeseries/sigma21"; the leading "/" is optional). `rows`
        and `cols` are half-open (begin, end) pairs or slice(begin, end); cols only for 2-D.
        """
        query = {"rows": _range(rows, "rows") if rows is not None else None,
                 "cols": _range(cols, "cols") if cols is not None else None}
        target = _with_query(f"/v1/results/{_quote(job_id)}/data/{_dataset_path(path)}", query)
        return Dataset.from_json(self._json("GET", target))

    def data(self, job_id, path, rows=None, cols=None):
        """Just the values of `dataset(...)`: a numpy array of the slice's shape when numpy is
        installed, else nested lists."""
        return self.dataset(job_id, path, rows=rows, cols=cols).values

    def fetch(self, job_id, path, chunk_size=CHUNK_SIZE, resume=True):
        """Downloads the HDF5 payload to `path` and returns its SHA-256 (hex).

        The body is streamed in `chunk_size` pieces to `path + ".partial"` and hashed as it
        arrives, so memory stays flat for any size; only when the hash matches the catalog's
        is the file renamed to `path`. A mismatch deletes the partial file and raises
        IntegrityError. With `resume`, a `.partial` left by an interrupted fetch is continued
        with a Range request (and started over should the result not match).
        """
        path = os.fspath(path)
        partial = path + ".partial"
        have = os.path.getsize(partial) if resume and os.path.exists(partial) else 0
        with self._lock:
            digest, expected = self._stream_payload(job_id, partial, have, chunk_size)
        if expected is None:   # no ETag: ask the catalog
            expected = self.result(job_id).payload.sha256
        if digest != expected:
            os.remove(partial)
            if have:
                return self.fetch(job_id, path, chunk_size, resume=False)
            raise IntegrityError(0, "demlab.system.006",
                                 f"downloaded SHA-256 {digest} differs from the catalog's "
                                 f"{expected}; nothing was written to {path}")
        os.replace(partial, path)
        return digest

    def _payload_response(self, job_id, have):
        """The payload's response from byte `have` on: 206 continues a partial file, 200 (the
        whole file) replaces it; a 416 (the partial is too long to be this payload's) starts
        over. Returns (response, whether to append)."""
        target = f"/v1/results/{_quote(job_id)}/payload"
        headers = {"Accept": "application/x-hdf5"}
        if have:
            headers["Range"] = f"bytes={have}-"
        resp = self._exchange("GET", target, headers=headers)
        if resp.status == 416 and have:
            resp.read()
            return self._payload_response(job_id, 0)
        if resp.status >= 400:
            raise _error_for(resp.status, resp.read(), resp.headers)
        return resp, resp.status == 206

    def _stream_payload(self, job_id, partial, have, chunk_size):
        """Writes the payload to `partial` while hashing it; returns (digest, the ETag's
        SHA-256 or None). A broken transfer keeps the partial file for a resumed fetch."""
        resp, append = self._payload_response(job_id, have)
        sha = hashlib.sha256()
        complete = False
        try:
            with open(partial, "ab" if append else "wb") as out:
                if append:
                    _hash_file(partial, sha, chunk_size)
                for chunk in iter(lambda: resp.read(chunk_size), b""):
                    out.write(chunk)
                    sha.update(chunk)
            complete = True
        except (http.client.HTTPException, socket.timeout, ConnectionError) as e:
            raise self._transport_error(e) from None
        finally:
            if not complete:   # an unread rest would corrupt the next request on this socket
                self._conn.close()
        etag = (resp.getheader("ETag") or "").strip('"')
        return sha.hexdigest(), (etag if re.fullmatch(r"[0-9a-f]{64}", etag) else None)

    # -- misc -----------------------------------------------------------------------------
    def health(self):
        """GET /v1/health (no token needed): a quick check that the daemon is up."""
        return self._json("GET", "/v1/health")


def _hash_file(path, sha, chunk_size):
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(chunk_size), b""):
            sha.update(chunk)


class _StreamBroken(Exception):
    """An event stream's connection failed (private: user callbacks' errors are never this)."""

    def __init__(self, timed_out=False):
        super().__init__()
        self.timed_out = timed_out


class _EventStream:
    """Follows GET /v1/jobs/{id}/events for Client.wait.

    Each stream gets a connection of its own: the daemon closes it after the final state, and
    the Client's keep-alive connection stays free for on_event callbacks that make requests.
    `last_id` resumes a dropped stream where it stopped (Last-Event-ID); `usable` turns False
    after SSE_MAX_FAILURES streams in a row end in an error without delivering an event, or
    when the daemon refuses the stream (the status request that follows says why).
    """

    def __init__(self, client, job_id, on_event):
        self.client, self.job_id, self.on_event = client, job_id, on_event
        self.last_id = None
        self.retry_s = 2.0        # the daemon's "retry:" hint, used between reconnects
        self.failures = 0
        self.delivered = False    # whether the last stream brought any event
        self.finished = False     # whether the final state event was seen
        self.usable = True

    def follow(self, deadline):
        """Reads one stream until the final state, its end, a failure or the deadline.
        Errors raised by on_event propagate unchanged."""
        conn = self.client._new_connection(self._read_timeout(deadline))
        self.delivered = False
        try:
            opened = self._open(conn)
            if opened is None:
                self.usable = False
                return
            self._read(*opened, deadline)
            self.failures = 0
        except _StreamBroken as e:
            if not (e.timed_out and _left(deadline) == 0) and not self.delivered:
                self.failures += 1
                self.usable = self.failures < SSE_MAX_FAILURES
        finally:
            conn.close()

    def missed_end(self):
        """True when events were seen but the stream broke before the final one: on_event
        should still see the rest, which the daemon replays from Last-Event-ID at once."""
        return self.usable and self.last_id is not None and not self.finished

    def pause(self, left):
        """Between streams: none after one that delivered events, else the daemon's retry
        hint, so a stream that keeps closing at once is not reopened in a tight loop."""
        if not self.delivered:
            time.sleep(self.retry_s if left is None else min(self.retry_s, left))

    def _open(self, conn):
        """Sends the request; (response, socket), or None when the daemon refused it."""
        headers = self.client._headers("text/event-stream")
        if self.last_id is not None:
            headers["Last-Event-ID"] = self.last_id
        try:
            conn.request("GET", f"{self.client._prefix}/v1/jobs/{_quote(self.job_id)}/events",
                         headers=headers)
            # Kept before getresponse(): http.client hands a "Connection: close" socket over
            # to the response and forgets it, but the timeout must still be adjustable.
            sock = conn.sock
            resp = conn.getresponse()
        except (OSError, http.client.HTTPException):
            raise _StreamBroken() from None
        if resp.status != 200:
            resp.read()
            return None
        return resp, sock

    def _read_timeout(self, deadline):
        left = _left(deadline)
        return SSE_READ_TIMEOUT if left is None else max(0.05, min(SSE_READ_TIMEOUT, left))

    def _readline(self, resp, sock, deadline):
        try:
            sock.settimeout(self._read_timeout(deadline))
            return resp.readline()
        except socket.timeout:
            raise _StreamBroken(timed_out=True) from None
        except (OSError, http.client.HTTPException):
            raise _StreamBroken() from None

    def _read(self, resp, sock, deadline):
        """Dispatches events (text/event-stream framing) until the final state or EOF."""
        event = {}
        while True:
            line = self._readline(resp, sock, deadline)
            if not line:
                return
            line = line.decode("utf-8", "replace").rstrip("\r\n")
            if line:
                if not line.startswith(":"):
                    name, _, value = line.partition(":")
                    value = value[1:] if value.startswith(" ") else value
                    event[name] = event[name] + "\n" + value if name in event else value
                continue
            if self._dispatch(event) or _left(deadline) == 0:
                return
            event = {}

    def _dispatch(self, event):
        """Handles one complete event; True when it is the job's final state."""
        if event.get("retry", "").isdigit():
            self.retry_s = int(event["retry"]) / 1000.0
        if "data" not in event:
            return False
        self.last_id = event.get("id", self.last_id)
        self.delivered = True
        try:
            data = json.loads(event["data"])
        except ValueError:
            return False
        kind = event.get("event", "message")
        if self.on_event is not None:
            self.on_event(kind, data)
        self.finished = (kind == "state" and isinstance(data, dict)
                         and data.get("state") in FINAL_STATES)
        return self.finished
