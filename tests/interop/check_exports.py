"""Reads a demlab export back and compares it with its payload (read with h5py, independently of
demlab's own reader). Usage: check_exports.py xyz|csv|xdmf PAYLOAD EXPORT; prints "<kind> ok" and
exits 0 when everything matches. Run by tests/interop with /usr/bin/python3."""
import csv
import os
import shlex
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

LEAD = ["id", "x", "y", "r"]


def fail(msg):
    raise SystemExit("check_exports: " + msg)


def snapshot_groups(f):
    return [f["snapshots"][k] for k in sorted(f["snapshots"])] if "snapshots" in f else []


def time_measure(f):
    """What the exports carry as a snapshot's time: the driving measure, lambda (the peak strain)
    for Series III, whose cell does not shear (gamma stays 0); gamma for the other series."""
    series = f.attrs.get("series", "")
    series = series.decode() if isinstance(series, bytes) else str(series)
    return "lambda" if series == "III" else "gamma"


def check_times(f, groups, times, what):
    """`times` (one per snapshot group) are the groups' driving measure, and frames apart."""
    m = time_measure(f)
    same(times, [g.attrs[m] for g in groups], f"{what} times (= {m})")
    if len(times) > 1 and not np.all(np.diff(np.asarray(times, float)) > 0):
        fail(f"{what}: times {list(times)} do not increase: the frames cannot be told apart")


def per_particle(g):
    """Names of the snapshot's 1-D per-particle datasets (not the contacts subgroup)."""
    n = g["x"].shape[0]
    return [k for k, v in g.items() if isinstance(v, h5py.Dataset) and v.shape == (n,)]


def same(a, b, what):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        fail(f"{what}: shape {a.shape} != {b.shape}")
    if not np.array_equal(a, b, equal_nan=True):  # shortest round-trip text: exact
        i = np.argmax(a != b)
        fail(f"{what}: element {i}: {a.flat[i]!r} != {b.flat[i]!r}")


def check_xyz(f, path):
    lines = open(path).read().splitlines()
    groups = snapshot_groups(f)
    at, times = 0, []
    for g in groups:
        n = int(lines[at])
        keys = dict(kv.split("=", 1) for kv in shlex.split(lines[at + 1]))
        rows = [ln.split() for ln in lines[at + 2:at + 2 + n]]
        at += 2 + n
        if n != g["x"].shape[0]:
            fail(f"{g.name}: {n} atoms, payload has {g['x'].shape[0]}")
        lattice = np.array(keys["Lattice"].split(), float).reshape(3, 3)
        a = g.attrs
        same(lattice, [[a["l1"], 0, 0], [a["offset"], a["l2"], 0], [0, 0, 1]], g.name + " Lattice")
        if int(keys["step"]) != a["step"] or float(keys["gamma"]) != a["gamma"]:
            fail(f"{g.name}: step/gamma {keys['step']}/{keys['gamma']}")
        if float(keys["lambda"]) != a["lambda"] or keys["time_measure"] != time_measure(f):
            fail(f"{g.name}: lambda/time_measure {keys['lambda']}/{keys.get('time_measure')}")
        times.append(float(keys["time"]))
        spec = keys["Properties"].split(":")
        cols, at_col = {}, 0
        for name, kind, width in zip(spec[0::3], spec[1::3], spec[2::3]):
            cols[name] = (at_col, kind, int(width))
            at_col += int(width)
        if any(len(r) != at_col for r in rows):
            fail(f"{g.name}: a row does not have {at_col} columns")
        table = np.array([r[1:] for r in rows], float)  # species (S) is column 0
        col = lambda name, k=0: table[:, cols[name][0] - 1 + k]
        if {r[0] for r in rows} != {"X"}:
            fail(f"{g.name}: species other than X")
        same(col("pos", 0), g["x"][:], g.name + " x")
        same(col("pos", 1), g["y"][:], g.name + " y")
        same(col("pos", 2), np.zeros(n), g.name + " z")
        same(col("radius"), g["r"][:], g.name + " radius")
        for name in per_particle(g):
            if name in ("x", "y", "r"):
                continue
            if name not in cols:
                fail(f"{g.name}/{name} missing from Properties")
            same(col(name), g[name][:], f"{g.name}/{name}")
        # Every disk inside the lattice: reduced coordinates in [0, 1).
        s = np.linalg.solve(lattice[:2, :2].T, np.vstack([col("pos", 0), col("pos", 1)]))
        if s.min() < 0 or s.max() >= 1:
            fail(f"{g.name}: a disk outside the Lattice (reduced {s.min()}..{s.max()})")
    if at != len(lines) or not groups:
        fail(f"{len(groups)} snapshots, {len(lines) - at} lines left over")
    check_times(f, groups, times, "xyz")


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    cols = list(zip(*rows[1:])) if len(rows) > 1 else [()] * len(header)
    parsed = {}
    for h, c in zip(header, cols):
        name, _, units = h.partition(" [")
        parsed[name] = (units.rstrip("]"), np.array([float(v) if v else np.nan for v in c]))
    return header, parsed


def check_columns(group, path, rank_names):
    _, cols = read_csv(path)
    for name in rank_names:
        ds = group[name]
        units, values = cols[name]
        if units != ds.attrs["units"]:
            fail(f"{path}: {name} units {units!r} != {ds.attrs['units']!r}")
        same(values, ds[:], f"{path}:{name}")
    extra = set(cols) - set(rank_names)
    if extra:
        fail(f"{path}: columns not in {group.name}: {sorted(extra)}")


def check_csv(f, out):
    ts = [k for k, v in f["timeseries"].items() if v.ndim == 1]
    check_columns(f["timeseries"], os.path.join(out, "timeseries.csv"), ts)
    prof = f["profiles"]
    check_columns(prof, os.path.join(out, "profiles.csv"), [k for k, v in prof.items() if v.ndim == 1])
    for name, ds in prof.items():
        if ds.ndim != 2:
            continue
        header, cols = read_csv(os.path.join(out, f"profile_{name}.csv"))
        rows, slices = ds.shape
        same(cols["row"][1], np.arange(rows), name + " row")
        same(cols["gamma"][1], prof["gamma"][:], name + " gamma")
        got = np.column_stack([cols[f"slice_{j}"][1] for j in range(slices)])
        same(got, ds[:], f"profile_{name}.csv")
        if cols["slice_0"][0] != ds.attrs["units"] or len(header) != 3 + slices:
            fail(f"profile_{name}.csv: header {header}")
    for g in snapshot_groups(f):
        path = os.path.join(out, f"snapshot_{g.name[-4:]}.csv")
        check_columns(g, path, per_particle(g))
        if read_csv(path)[0][:4] != [f"{k} [{g[k].attrs['units']}]" for k in LEAD]:
            fail(f"{path}: id, x, y, r do not lead")


XDMF_TYPES = {("Float", "8"): "float64", ("Float", "4"): "float32", ("Int", "4"): "int32",
              ("Int", "8"): "int64", ("UChar", "1"): "uint8"}


def check_xdmf(f, path):
    root = ET.parse(path).getroot()
    if root.tag != "Xdmf" or root.get("Version") != "3.0":
        fail("root is not <Xdmf Version=3.0>")
    here = os.path.dirname(os.path.abspath(path))
    seen = set()
    # Every HDF reference resolves, with the stated shape and type.
    for item in root.iter("DataItem"):
        dims = tuple(int(d) for d in item.get("Dimensions").split())
        if item.get("Format") == "XML":
            if len(item.text.split()) != int(np.prod(dims)):
                fail(f"inline DataItem of {len(item.text.split())} values, Dimensions {dims}")
            continue
        file, _, obj = item.text.strip().partition(":")
        with h5py.File(os.path.join(here, file), "r") as other:
            if obj not in other:
                fail(f"{file}:{obj} does not exist")
            ds = other[obj]
            if ds.shape != dims:
                fail(f"{obj}: Dimensions {dims}, dataset {ds.shape}")
            if XDMF_TYPES[(item.get("NumberType"), item.get("Precision"))] != str(ds.dtype):
                fail(f"{obj}: {item.get('NumberType')}{item.get('Precision')} vs {ds.dtype}")
        seen.add(obj)
    grids = {g.get("Name"): g for g in root.find("Domain").findall("Grid")}
    prof = {k: v for k, v in f["profiles"].items() if v.ndim == 2}
    if prof:
        g = grids["profiles"]
        topo = g.find("Topology")
        shape = next(iter(prof.values())).shape
        if topo.get("TopologyType") != "2DCoRectMesh" or topo.get("Dimensions") != f"{shape[0]} {shape[1]}":
            fail("profiles topology " + str(topo.attrib))
        names = {a.get("Name") for a in g.findall("Attribute")}
        if names != set(prof):
            fail(f"profile attributes {sorted(names)} != {sorted(prof)}")
    snaps = snapshot_groups(f)
    if snaps:
        coll = grids["snapshots"]
        if coll.get("CollectionType") != "Temporal":
            fail("snapshots are not a temporal collection")
        children = coll.findall("Grid")
        if len(children) != len(snaps):
            fail(f"{len(children)} snapshot grids, payload has {len(snaps)}")
        check_times(f, snaps, [float(c.find("Time").get("Value")) for c in children], "xdmf")
        for child, s in zip(children, snaps):
            n = s["x"].shape[0]
            info = {i.get("Name"): i.get("Value") for i in child.findall("Information")}
            if info.get("time_measure") != time_measure(f) or float(info["lambda"]) != s.attrs[
                    "lambda"] or float(info["gamma"]) != s.attrs["gamma"]:
                fail(f"{s.name} Information {info}")
            topo = child.find("Topology")
            if topo.get("TopologyType") != "Polyvertex" or int(topo.get("NumberOfElements")) != n:
                fail(s.name + " topology " + str(topo.attrib))
            geo = child.find("Geometry")
            items = geo.findall("DataItem")
            if geo.get("GeometryType") != "X_Y_Z" or [i.text for i in items[:2]] != [
                    f"{os.path.relpath(f.filename, here)}:{s.name}/{c}" for c in ("x", "y")]:
                fail(s.name + " geometry")
            if set(items[2].text.split()) != {"0"}:
                fail(s.name + " z is not zero")
            names = {a.get("Name") for a in child.findall("Attribute")}
            if names != set(per_particle(s)) - {"x", "y"}:
                fail(f"{s.name} attributes {sorted(names)}")
    if not seen:
        fail("no HDF DataItem")


def main():
    kind, payload, export = sys.argv[1:4]
    with h5py.File(payload, "r") as f:
        {"xyz": check_xyz, "csv": check_csv, "xdmf": check_xdmf}[kind](f, export)
    print(kind + " ok")


if __name__ == "__main__":
    main()
