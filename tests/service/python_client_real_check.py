"""Drives client/python/demlab_client.py against a running demlabd with the REAL runner
(DEMLAB_SERVER): a tiny Series III run (64 disks, a few seconds), then its datasets through the
data endpoint as numpy arrays, checked against the listing's dims and against the downloaded
HDF5 payload. Exit 0 and "python client real ok" on success; 77 (skipped) without numpy.

    DEMLAB_SERVER=http://127.0.0.1:PORT /usr/bin/python3 python_client_real_check.py CLIENT TMP
"""
import os
import sys
import uuid

CLIENT_DIR, TMP_DIR = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
sys.path.insert(0, CLIENT_DIR)
import demlab_client as dc  # noqa: E402
from demlab_client import Client, Dataset, DatasetInfo, Invalid, NotFound  # noqa: E402

try:
    import numpy as np
except ImportError:
    print("numpy not installed (Debian package python3-numpy): skipped")
    sys.exit(77)

SPEC = {"schema_version": 1, "series": "III", "seed": 11,
        "label": "python-client-real-" + uuid.uuid4().hex[:8],
        "assembly": {"generate": {"particles": 64}},
        "loading": {"gamma_max": 0.002, "n": 8, "phi": 0.0, "rate": {"inertial_number": 0.001}},
        "outputs": {"profile_interval": 0.001, "timeseries_interval": 0.0005, "slices": 8}}


def expect(cond, *what):
    """assert that survives python -O and says what was seen."""
    if not cond:
        raise SystemExit("FAILED: " + " ".join(str(w) for w in what))


def check_series(job, listing):
    """A 1-D dataset: the whole of it has the listing's dims, with or without the leading '/',
    and a row slice is the matching part of it."""
    info = listing["/timeseries/sigma21"]
    sigma21 = job.data("/timeseries/sigma21")
    expect(isinstance(sigma21, np.ndarray), type(sigma21))
    expect(sigma21.shape == info.dims and len(sigma21) == info.dims[0], sigma21.shape, info)
    expect(sigma21.dtype == np.dtype(info.dtype) and np.isfinite(sigma21).all(), sigma21)
    expect(np.array_equal(job.data("timeseries/sigma21"), sigma21), "relative path")
    n = info.dims[0]
    expect(n >= 2, "too few rows", n)
    tail = job.data("/timeseries/sigma21", rows=(1, n))
    expect(tail.shape == (n - 1,) and np.array_equal(tail, sigma21[1:]), tail)
    ds = job.dataset("/timeseries/sigma21", rows=slice(0, 2))
    expect(isinstance(ds, Dataset) and ds.values.shape == (2,) and ds.dims == info.dims, ds)
    expect(ds.units == info.units == "p0" and ds.description and ds.rows == (0, 2), ds)
    expect(ds.raw["data"] == sigma21[:2].tolist(), ds.raw)
    return sigma21


def check_profile(job, listing):
    """A 2-D dataset: whole, and row and column slices, have the right shapes and values."""
    info = listing["/profiles/u1"]
    expect(len(info.dims) == 2, info)
    rows, cols = info.dims
    u1 = job.data("/profiles/u1")
    expect(u1.shape == (rows, cols), u1.shape, info)
    r1, c0 = min(2, rows), min(1, cols - 1)
    part = job.data("/profiles/u1", rows=(0, r1), cols=(c0, cols))
    expect(part.shape == (r1, cols - c0), part.shape)
    expect(np.array_equal(part, u1[0:r1, c0:cols]), part, u1)
    one = job.data("profiles/u1", rows=(rows - 1, rows), cols=slice(0, 1))
    expect(one.shape == (1, 1) and one[0, 0] == u1[-1, 0], one)
    return u1


def check_refusals(job, listing):
    e = None
    try:
        job.data("/timeseries/no_such_dataset")
    except NotFound as err:
        e = err
    expect(e and "/timeseries/sigma21" in e.problem.get("available", []), e)
    n = listing["/timeseries/sigma21"].dims[0]
    try:
        job.data("/timeseries/sigma21", rows=(0, n + 1))
        raise SystemExit("FAILED: rows beyond the dataset accepted")
    except Invalid as err:
        expect(err.status == 400 and err.code == "demlab.request.004", err)


def check_without_numpy(job, n):
    """Without numpy the same call gives nested lists."""
    saved = list(dc._NUMPY)
    dc._NUMPY[:] = [None]
    try:
        values = job.data("/timeseries/sigma21")
        grid = job.data("/profiles/u1", rows=(0, 1))
    finally:
        dc._NUMPY[:] = saved
    expect(isinstance(values, list) and len(values) == n, type(values))
    expect(isinstance(grid, list) and isinstance(grid[0], list), type(grid))


def check_payload(job, sigma21, u1):
    """The downloaded payload holds the same numbers the data endpoint served."""
    res = job.result()
    path = os.path.join(TMP_DIR, f"{job.id}.h5")
    digest = job.fetch(path)
    expect(digest == res.payload.sha256 and os.path.getsize(path) == res.payload.size_bytes, res)
    expect(res.provenance.steps and res.provenance.seed == SPEC["seed"], res.provenance)
    try:
        import h5py
    except ImportError:
        print("h5py not installed: payload comparison skipped")
        return
    with h5py.File(path, "r") as f:
        expect(np.array_equal(f["timeseries/sigma21"][()], sigma21, equal_nan=True), "sigma21")
        expect(np.array_equal(f["profiles/u1"][()], u1, equal_nan=True), "u1")


def main():
    with Client() as c:
        job = c.submit(SPEC)
        status = job.wait(timeout=600).raise_for_state()
        expect(status.label == SPEC["label"], status)
        listing = {d.path: d for d in job.datasets()}
        expect(all(isinstance(d, DatasetInfo) for d in listing.values()), listing)
        expect({"/timeseries/sigma21", "/profiles/u1"} <= set(listing), sorted(listing))
        sigma21 = check_series(job, listing)
        u1 = check_profile(job, listing)
        check_refusals(job, listing)
        check_without_numpy(job, len(sigma21))
        check_payload(job, sigma21, u1)
        expect(c.connects == 1, "connections opened:", c.connects)
    print(f"ok: {job.id}: sigma21 {sigma21.shape}, u1 {u1.shape}, {len(listing)} datasets")
    print("python client real ok")


if __name__ == "__main__":
    main()
