"""Minimal client for demlabd (standard library only: urllib, json, hashlib).

    from demlab_client import Client
    c = Client()                       # DEMLAB_SERVER / DEMLAB_TOKEN or http://127.0.0.1:8080
    job = c.submit(spec_dict)          # {"id": ..., "state": "queued", ...}
    final = c.wait(job["id"])          # follows the SSE stream (or polls)
    c.fetch(job["id"], "out.h5")       # verifies the SHA-256 against the catalog
"""
import hashlib
import json
import os
import time
import urllib.error
import urllib.parse
import urllib.request

FINAL_STATES = ("succeeded", "failed", "cancelled")


class DemlabError(Exception):
    """An RFC 9457 problem from the daemon (status, code, detail) or a transport failure."""

    def __init__(self, status, code, detail, problem=None):
        super().__init__(f"{status} {code}: {detail}")
        self.status, self.code, self.detail, self.problem = status, code, detail, problem or {}


class Client:
    """A connection to one demlabd.

    `server` defaults to $DEMLAB_SERVER, else http://127.0.0.1:8080; `token` (a bearer token) to
    $DEMLAB_TOKEN, else none (quickstart mode). `timeout` is per request, in seconds. Every method
    raises DemlabError when the daemon refuses a request or cannot be reached.
    """

    def __init__(self, server=None, token=None, timeout=30.0):
        self.server = (server or os.environ.get("DEMLAB_SERVER") or "http://127.0.0.1:8080").rstrip("/")
        self.token = token if token is not None else os.environ.get("DEMLAB_TOKEN", "")
        self.timeout = timeout

    # -- plumbing -------------------------------------------------------------------------
    def _request(self, method, path, body=None, headers=None, raw=False, timeout=None):
        h = {"Accept": "application/json"}
        if self.token:
            h["Authorization"] = "Bearer " + self.token
        data = None
        if body is not None:
            data = json.dumps(body).encode()
            h["Content-Type"] = "application/json"
        h.update(headers or {})
        req = urllib.request.Request(self.server + path, data=data, method=method, headers=h)
        try:
            with urllib.request.urlopen(req, timeout=timeout or self.timeout) as resp:
                payload = resp.read()
                return (payload, dict(resp.headers), resp.status) if raw else json.loads(payload)
        except urllib.error.HTTPError as e:
            text = e.read().decode(errors="replace")
            try:
                p = json.loads(text)
                raise DemlabError(e.code, p.get("code", ""), p.get("detail", ""), p) from None
            except ValueError:
                raise DemlabError(e.code, "", text[:200]) from None
        except urllib.error.URLError as e:
            raise DemlabError(0, "connection", f"cannot reach {self.server}: {e.reason}") from None

    # -- jobs -----------------------------------------------------------------------------
    def submit(self, spec, force=False, priority=0, idempotency_key=None):
        """Submits an experiment or a campaign ({"campaign": ...}); returns the reply body.

        The reply is the job ({"id", "state", ...}) or, for a campaign, {"id", "job_ids"}.
        `force` reruns a spec that already succeeded (otherwise its job is returned);
        `priority` is -10..10; the same `idempotency_key` makes a retried submission safe.
        """
        q = {}
        if force:
            q["force"] = "true"
        if priority:
            q["priority"] = str(priority)
        path = "/v1/jobs" + ("?" + urllib.parse.urlencode(q) if q else "")
        h = {"Idempotency-Key": idempotency_key} if idempotency_key else {}
        return self._request("POST", path, spec, h)

    def get(self, job_id):
        """The job: {"id", "state", "progress", "strain", "eta_s", "error", ...}."""
        return self._request("GET", "/v1/jobs/" + urllib.parse.quote(job_id))

    def cancel(self, job_id):
        """Asks the daemon to cancel the job; returns the job with its new state."""
        return self._request("DELETE", "/v1/jobs/" + urllib.parse.quote(job_id))

    def list_jobs(self, limit=100, **filters):
        """Yields jobs matching the filters (state, series, n, phi, gamma_o, campaign, ...)."""
        q = {k: v for k, v in filters.items() if v is not None}
        q["limit"] = str(limit)
        cursor = None
        while True:
            if cursor:
                q["cursor"] = cursor
            page = self._request("GET", "/v1/jobs?" + urllib.parse.urlencode(q))
            yield from page["items"]
            cursor = page.get("next_cursor")
            if not cursor:
                return

    def campaign(self, campaign_id):
        """A campaign: its jobs and their states."""
        return self._request("GET", "/v1/campaigns/" + urllib.parse.quote(campaign_id))

    def campaign_analysis(self, campaign_id):
        """The paper's analyses over the campaign's finished payloads (GET .../analysis): per
        series present, e.g. ["series_iii"]["rotation_ratio"] = {"mean", "se", "n"}."""
        return self._request(
            "GET", "/v1/campaigns/" + urllib.parse.quote(campaign_id) + "/analysis")

    def wait(self, job_id, timeout=None, use_sse=True, on_event=None):
        """Blocks until the job is final; returns the job. SSE first, polling as a fallback.

        `timeout` (s) raises TimeoutError when the job is still running by then;
        `on_event(type, data)` sees every server-sent event ("progress", "state", ...).
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        last_id = ""
        while True:
            if use_sse:
                try:
                    last_id = self._follow_events(job_id, last_id, on_event, deadline)
                except (DemlabError, OSError):
                    use_sse = False
            job = self.get(job_id)
            if job["state"] in FINAL_STATES:
                return job
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"job {job_id} still {job['state']}")
            if not use_sse:
                time.sleep(0.5)

    def _follow_events(self, job_id, last_id, on_event, deadline):
        h = {"Accept": "text/event-stream"}
        if self.token:
            h["Authorization"] = "Bearer " + self.token
        if last_id:
            h["Last-Event-ID"] = last_id
        left = None if deadline is None else max(1.0, deadline - time.monotonic())
        req = urllib.request.Request(f"{self.server}/v1/jobs/{urllib.parse.quote(job_id)}/events",
                                     headers=h)
        with urllib.request.urlopen(req, timeout=left or 60.0) as resp:
            event = {}
            for raw in resp:
                line = raw.decode().rstrip("\r\n")
                if not line:
                    if event.get("data"):
                        last_id = event.get("id", last_id)
                        data = json.loads(event["data"])
                        if on_event:
                            on_event(event.get("event", "message"), data)
                        if event.get("event") == "state" and data.get("state") in FINAL_STATES:
                            return last_id
                    event = {}
                elif not line.startswith(":"):
                    field, _, value = line.partition(":")
                    event[field] = event.get(field, "") + value.lstrip(" ")
        return last_id

    # -- results --------------------------------------------------------------------------
    def result(self, job_id):
        """The result of a succeeded job: summary metrics and the payload's size and sha256."""
        return self._request("GET", "/v1/results/" + urllib.parse.quote(job_id))

    def datasets(self, job_id):
        """Every dataset of the job's payload: [{"path", "dims", "units", ...}, ...]."""
        return self._request("GET", f"/v1/results/{urllib.parse.quote(job_id)}/data")["datasets"]

    def data(self, job_id, dataset, rows=None, cols=None):
        """A dataset or slice as {"dims", "data", "units", ...}; rows/cols are (begin, end)."""
        q = {}
        if rows:
            q["rows"] = f"{rows[0]}:{rows[1]}"
        if cols:
            q["cols"] = f"{cols[0]}:{cols[1]}"
        path = f"/v1/results/{urllib.parse.quote(job_id)}/data/{dataset}"
        return self._request("GET", path + ("?" + urllib.parse.urlencode(q) if q else ""))

    def fetch(self, job_id, path):
        """Downloads the HDF5 payload to `path` after checking its SHA-256; returns the digest."""
        want = self.result(job_id)["payload"]["sha256"]
        body, _, _ = self._request("GET", f"/v1/results/{urllib.parse.quote(job_id)}/payload",
                                   raw=True, headers={"Accept": "application/x-hdf5"},
                                   timeout=max(self.timeout, 300))
        got = hashlib.sha256(body).hexdigest()
        if got != want:
            raise DemlabError(0, "demlab.system.006",
                              f"downloaded SHA-256 {got} differs from the catalog's {want}")
        tmp = path + ".partial"
        with open(tmp, "wb") as f:
            f.write(body)
        os.replace(tmp, path)
        return got
