#!/usr/bin/python3
"""Submits a small Series III campaign (n = 2, 4, 8), waits for it, reads each job's time series
through the data endpoint, checks them against the payload opened with h5py, and plots sigma21
against the peak strain Gamma into a PNG.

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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--server")
    ap.add_argument("--token")
    ap.add_argument("--out", default="sigma21_vs_gamma.png")
    ap.add_argument("--particles", type=int, default=200)
    ap.add_argument("--gamma-max", type=float, default=0.002)
    a = ap.parse_args()
    fig, ax = plt.subplots(figsize=(6, 4))
    with Client(a.server, a.token) as c, tempfile.TemporaryDirectory() as tmp:
        camp = c.submit(campaign(a.particles, a.gamma_max))
        print("campaign", camp.id, "jobs", ", ".join(camp.job_ids))
        for job, status in zip(camp.jobs, camp.wait()):
            if not status.succeeded:
                print(f"job {job.id} ended {status.state}: {status.error}", file=sys.stderr)
                continue
            # The time series come straight from the data endpoint as numpy arrays ...
            # Series III is driven by the peak strain Gamma (/timeseries/lambda); the cell
            # shear /timeseries/gamma stays 0 (docs/payload-format.md).
            peak = job.data("/timeseries/lambda")
            sigma21 = job.data("/timeseries/sigma21")
            # ... and the whole payload, for h5py, is streamed to disk with its SHA-256 checked.
            path = os.path.join(tmp, job.id + ".h5")
            job.fetch(path)
            with h5py.File(path, "r") as f:
                assert np.array_equal(f["timeseries/sigma21"][()], sigma21)
            ax.plot(peak, sigma21, label=f"n = {status.index.get('n', '?')}")
    ax.set_xlabel("Gamma (peak strain)")
    ax.set_ylabel("sigma21 / p0")
    ax.set_title("Series III: sigma21 vs Gamma")
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
