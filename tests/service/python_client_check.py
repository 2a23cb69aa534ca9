"""Drives client/python/demlab_client.py against a running demlabd (DEMLAB_SERVER); exit 0 on
success. Run by the service integration tests with /usr/bin/python3."""
import os
import sys

sys.path.insert(0, sys.argv[1])
from demlab_client import Client, DemlabError  # noqa: E402

spec = {"schema_version": 1, "series": "III", "seed": 11,
        "assembly": {"generate": {"particles": 64}},
        "loading": {"gamma_max": 0.002, "n": 8, "phi": 0.0, "rate": {"inertial_number": 0.001}},
        "outputs": {"profile_interval": 0.001, "timeseries_interval": 0.0005, "slices": 8}}
c = Client()
job = c.submit(spec, idempotency_key="py-1")
again = c.submit(spec, idempotency_key="py-1")
assert again["id"] == job["id"], (job, again)
events = []
final = c.wait(job["id"], timeout=60, on_event=lambda t, d: events.append(t))
assert final["state"] == "succeeded", final
assert "progress" in events, events
assert any(j["id"] == job["id"] for j in c.list_jobs(limit=2, state="succeeded"))
digest = c.fetch(job["id"], os.path.join(sys.argv[2], "py.h5"))
assert digest == c.result(job["id"])["payload"]["sha256"]
try:
    c.get("nope")
    raise SystemExit("expected a 404")
except DemlabError as e:
    assert e.status == 404 and e.code == "demlab.resource.001", e
print("python client ok")
