"""Drives client/python/demlab_client.py over https against a demlabd that terminates TLS itself
(--tls-cert/--tls-key, the FAKE runner); exit 0 and "python client tls ok" on success.

    DEMLAB_SERVER=https://localhost:PORT /usr/bin/python3 python_client_tls_check.py \
        CLIENT_DIR CAFILE OUT_DIR

Run by ServiceTls.PythonClientSpeaksHttpsWithCafile. CAFILE is the lab CA that signed the
daemon's certificate; downloads go to OUT_DIR.
"""
import hashlib
import os
import sys

CLIENT_DIR, CAFILE, OUT_DIR = (os.path.abspath(a) for a in sys.argv[1:4])
sys.path.insert(0, CLIENT_DIR)
from demlab_client import Client, ConnectionFailed, JobStatus  # noqa: E402

SPEC = {"schema_version": 1, "series": "III", "seed": 7,
        "assembly": {"generate": {"particles": 64}},
        "loading": {"gamma_max": 0.002, "n": 8, "phi": 0.0,
                    "rate": {"inertial_number": 0.001}},
        "outputs": {"profile_interval": 0.001, "timeseries_interval": 0.0005, "slices": 8}}


def expect(cond, *what):
    """assert that survives python -O and says what was seen."""
    if not cond:
        raise SystemExit("FAILED: " + " ".join(str(w) for w in what))


def main():
    server = os.environ["DEMLAB_SERVER"]
    expect(server.startswith("https://"), server)
    with Client(server, cafile=CAFILE, timeout=20) as c:
        expect(c.health().get("status") == "ok", "health")
        job = c.submit(SPEC)
        kinds = []
        final = job.wait(timeout=60, on_event=lambda kind, data: kinds.append(kind))
        expect(isinstance(final, JobStatus) and final.succeeded, final)
        expect(kinds and kinds[-1] == "state", "events over the TLS stream", kinds)
        expect(job.id in [j.id for j in c.list_jobs(limit=10)], "list")
        # A payload streamed in chunks (the file body path), on the same keep-alive connection.
        path = os.path.join(OUT_DIR, "payload.h5")
        digest = job.fetch(path, chunk_size=256)
        with open(path, "rb") as f:
            expect(hashlib.sha256(f.read()).hexdigest() == digest, "fetched payload's hash")
        expect(c.connects == 1, "one keep-alive TLS connection served it all:", c.connects)
    # Without the lab CA the daemon's certificate is not trusted: nothing is sent.
    try:
        Client(server, timeout=20).health()
    except ConnectionFailed as e:
        expect("CERTIFICATE_VERIFY_FAILED" in str(e), "untrusted:", e)
    else:
        raise SystemExit("FAILED: a client without the CA trusted the daemon")
    print("python client tls ok")


if __name__ == "__main__":
    main()
