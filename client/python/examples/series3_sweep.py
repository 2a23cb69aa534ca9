#!/usr/bin/python3
"""Submits a small Series III campaign (n = 2, 4, 8), waits for it, loads the profiles of each
payload with h5py and plots sigma21 against gamma into a PNG.

    /usr/bin/python3 client/python/examples/series3_sweep.py [--server URL] [--out sigma21.png]

Needs a running demlabd (DEMLAB_SERVER/DEMLAB_TOKEN are honoured) and Debian's
python3-h5py/numpy/matplotlib.
"""
import argparse
import os
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from demlab_client import Client  # noqa: E402

import h5py  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def campaign(particles, gamma_max):
    base = {
        "schema_version": 1,
        "series": "III",
        "seed": 1,
        "assembly": {"generate": {"particles": particles}},
        "loading": {"gamma_max": gamma_max, "phi": 0.0, "rate": {"inertial_number": 1e-3}},
        "outputs": {"profile_interval": gamma_max / 10, "timeseries_interval": gamma_max / 50,
                    "slices": 16},
    }
    return {"schema_version": 1,
            "campaign": {"name": "series3-sweep-example", "base": base,
                         "sweep": {"loading.n": [2, 4, 8]}, "mode": "product"}}


def find(h5, names):
    """First dataset whose path ends with one of `names` (payload layout: docs/payload-format.md)."""
    hits = []
    h5.visititems(lambda p, o: hits.append(p) if isinstance(o, h5py.Dataset) else None)
    for n in names:
        for p in hits:
            if p.endswith(n):
                return h5[p][()]
    raise KeyError(f"none of {names} in payload (has {hits})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--server")
    ap.add_argument("--token")
    ap.add_argument("--out", default="sigma21_vs_gamma.png")
    ap.add_argument("--particles", type=int, default=200)
    ap.add_argument("--gamma-max", type=float, default=0.002)
    a = ap.parse_args()
    c = Client(a.server, a.token)
    acc = c.submit(campaign(a.particles, a.gamma_max))
    print("campaign", acc["id"], "jobs", ", ".join(acc["job_ids"]))
    fig, ax = plt.subplots(figsize=(6, 4))
    with tempfile.TemporaryDirectory() as tmp:
        for jid in acc["job_ids"]:
            job = c.wait(jid)
            if job["state"] != "succeeded":
                print(f"job {jid} ended {job['state']}: {job.get('error')}", file=sys.stderr)
                continue
            path = os.path.join(tmp, jid + ".h5")
            c.fetch(jid, path)
            with h5py.File(path, "r") as f:
                gamma = np.asarray(find(f, ["timeseries/gamma", "gamma"])).ravel()
                sigma21 = np.asarray(find(f, ["timeseries/sigma21", "sigma21"]))
                if sigma21.ndim > 1:  # profiles: average over slices
                    sigma21 = sigma21.mean(axis=tuple(range(1, sigma21.ndim)))
                m = min(len(gamma), len(sigma21))
                n = job["index"].get("n", "?")
                ax.plot(gamma[:m], sigma21[:m], label=f"n = {n}")
    ax.set_xlabel("gamma")
    ax.set_ylabel("sigma21 / p0")
    ax.set_title("Series III: sigma21 vs gamma")
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
