"""Reads a `demlab export --format vtk` directory back with VTK itself (python3-vtk9: the
readers ParaView uses) and compares it with the payload, read with h5py.

  check_vtk.py PAYLOAD EXPORT_DIR
      checks one export; prints "vtk ok".
  check_vtk.py --demlab DEMLAB --make-payloads TOOL --work DIR
      the ctest: TOOL writes the hand-made payloads (a Series I-like one and a Series III-like one,
      gamma 0 with lambda increasing) into DIR, DEMLAB exports each, and each export is checked.

Both encodings are exported (the default, base64 binary arrays, and --ascii) and checked alike.
Checked, per snapshot: the .pvd's time steps as vtkXMLCollectionReader reports them (= the
driving measure, lambda for Series III, gamma otherwise; increasing), the number of points and of
vertex cells (= particles), the points (x, y, 0), the point-data arrays (names, VTK types,
values, exactly) and the field data (cell, gamma, lambda, step, TimeValue, units); the cell
outline's corners. Exits 77 when `import vtk` fails (the test is then skipped), 1 on a mismatch.
Run by tests/interop with /usr/bin/python3."""
import argparse
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

try:
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
except ImportError as e:  # python3-vtk9 not installed
    print(f"check_vtk: SKIP: cannot import vtk ({e}); install python3-vtk9")
    sys.exit(77)

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_exports import check_times, fail, per_particle, same, snapshot_groups, time_measure  # noqa: E402

# VTK's type of each payload dtype (vtkDataArray.GetDataType()).
VTK_TYPES = {"float64": vtk.VTK_DOUBLE, "float32": vtk.VTK_FLOAT, "int32": vtk.VTK_INT,
             "int64": vtk.VTK_LONG_LONG, "uint8": vtk.VTK_UNSIGNED_CHAR}


def collection(pvd):
    """(timestep, file) of each DataSet of a .pvd, as ParaView's PVD reader takes them (VTK 9.1
    itself has no .pvd reader: its vtkXMLCollectionReader moved to ParaView)."""
    root = ET.parse(pvd).getroot()
    if root.get("type") != "Collection" or root.find("Collection") is None:
        fail(f"{pvd}: not a VTKFile of type Collection")
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def read_vtp(path):
    """The PolyData VTK reads from `path`, and the time steps its reader reports (VTK takes them
    from the field-data array TimeValue, as ParaView does for a file series)."""
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(path)
    reader.Update()
    if reader.GetErrorCode() != 0 or reader.GetOutput() is None:
        fail(f"{path}: VTK cannot read it")
    info = reader.GetOutputInformation(0)
    key = vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS()
    return reader.GetOutput(), (list(info.Get(key)) if info.Has(key) else [])


def field(poly, name):
    arr = poly.GetFieldData().GetAbstractArray(name)
    if arr is None:
        fail(f"field data {name!r} missing")
    if isinstance(arr, vtk.vtkStringArray):
        return [arr.GetValue(i) for i in range(arr.GetNumberOfValues())]
    return vtk_to_numpy(arr)


def check_fields(poly, g, measure, what):
    a = g.attrs
    for name in ("l1", "l2", "offset", "shear", "gamma", "lambda", "step"):
        same(field(poly, name), [a[name]], f"{what} field {name}")
    same(field(poly, "TimeValue"), [a[measure]], f"{what} field TimeValue")
    if field(poly, "time_measure") != [measure]:
        fail(f"{what}: time_measure {field(poly, 'time_measure')} != {measure}")


def expected_arrays(g):
    """Point-data array name -> payload dataset: id, radius (r), then all others but x, y."""
    names = {"id": "id", "radius": "r"}
    names.update({k: k for k in per_particle(g) if k not in ("id", "r", "x", "y")})
    return names


def check_particles(poly, g, measure, what):
    n = g["x"].shape[0]
    if poly.GetNumberOfPoints() != n:
        fail(f"{what}: {poly.GetNumberOfPoints()} points, payload has {n} particles")
    if poly.GetNumberOfVerts() != n or poly.GetNumberOfCells() != n:
        fail(f"{what}: {poly.GetNumberOfVerts()} vertex cells of {poly.GetNumberOfCells()}, want {n}")
    conn = vtk_to_numpy(poly.GetVerts().GetConnectivityArray())
    same(conn, np.arange(n), f"{what} vertex connectivity")
    pts = vtk_to_numpy(poly.GetPoints().GetData())
    same(pts, np.column_stack([g["x"][:], g["y"][:], np.zeros(n)]), f"{what} points")
    pd = poly.GetPointData()
    got = {pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())}
    want = expected_arrays(g)
    if got != set(want):
        fail(f"{what}: point data {sorted(got)} != {sorted(want)}")
    units = field(poly, "units")
    for name, ds in want.items():
        arr = pd.GetArray(name)
        if arr.GetDataType() != VTK_TYPES[str(g[ds].dtype)]:
            fail(f"{what}/{name}: VTK type {arr.GetDataTypeAsString()}, payload {g[ds].dtype}")
        same(vtk_to_numpy(arr), g[ds][:], f"{what}/{name}")
        if f"{name} [{g[ds].attrs['units']}]" not in units:
            fail(f"{what}: units {units} lack {name} [{g[ds].attrs['units']}]")
    if pd.GetScalars() is None or pd.GetScalars().GetName() != "radius":
        fail(f"{what}: radius is not the active scalars")
    check_fields(poly, g, measure, what)


def check_cell(poly, g, measure, what):
    a = g.attrs
    corners = [[0, 0, 0], [a["l1"], 0, 0], [a["l1"] + a["offset"], a["l2"], 0], [a["offset"], a["l2"], 0]]
    same(vtk_to_numpy(poly.GetPoints().GetData()), corners, f"{what} corners")
    if poly.GetNumberOfLines() != 1:
        fail(f"{what}: {poly.GetNumberOfLines()} lines, want the one outline")
    check_fields(poly, g, measure, what)


def check_collection(f, out, pvd, groups, check_one):
    entries = collection(os.path.join(out, pvd))
    if len(entries) != len(groups):
        fail(f"{pvd}: {len(entries)} data sets for {len(groups)} snapshots")
    check_times(f, groups, [t for t, _ in entries], pvd)
    measure = time_measure(f)
    for g, (t, file) in zip(groups, entries):
        poly, steps = read_vtp(os.path.join(out, file))
        if steps != [t]:
            fail(f"{file}: VTK's reader gives time steps {steps}, the .pvd {t}")
        check_one(poly, g, measure, file)


def check(payload, out):
    with h5py.File(payload, "r") as f:
        groups = snapshot_groups(f)
        if not groups:
            fail(f"{payload} has no snapshots")
        check_collection(f, out, "particles.pvd", groups, check_particles)
        check_collection(f, out, "cell.pvd", groups, check_cell)
    print(f"vtk ok: {out}")


def ctest(demlab, make_payloads, work):
    subprocess.run([make_payloads, work], check=True)
    for stem in ("series_i", "series_iii"):
        payload = os.path.join(work, stem + ".h5")
        out = os.path.join(work, stem + "_vtk")  # the default output directory: binary arrays
        ascii_out = os.path.join(work, stem + "_vtk_ascii")
        for d in (out, ascii_out):
            shutil.rmtree(d, ignore_errors=True)
        subprocess.run([demlab, "export", payload, "--format", "vtk"], check=True)
        subprocess.run([demlab, "export", payload, "--format", "vtk", "--ascii", "-o", ascii_out],
                       check=True)
        for d, encoding in ((out, "binary"), (ascii_out, "ascii")):
            for name in os.listdir(d):
                if name.endswith(".vtp"):
                    text = open(os.path.join(d, name)).read()
                    other = "ascii" if encoding == "binary" else "binary"
                    if (f'<DataArray type="Float64" Name="Points" NumberOfComponents="3" '
                            f'format="{encoding}">') not in text or \
                            f'Name="Points" NumberOfComponents="3" format="{other}"' in text:
                        fail(f"{d}/{name}: Points not written as {encoding}")
            check(payload, d)


def main():
    if len(sys.argv) == 3 and not sys.argv[1].startswith("-"):
        check(sys.argv[1], sys.argv[2])
        return
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--demlab", required=True)
    p.add_argument("--make-payloads", required=True)
    p.add_argument("--work", required=True)
    a = p.parse_args()
    ctest(a.demlab, a.make_payloads, a.work)


if __name__ == "__main__":
    main()
