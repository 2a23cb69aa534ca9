"""PEP 517 build backend for demlab-client, standard library only.

Why not setuptools: pip builds a pyproject.toml project in an isolated environment that sees
none of the system's packages, so `pip install --no-index ./client/python` could not find
setuptools. This backend needs nothing: it zips the client module and its metadata into a wheel.
Hooks: build_wheel, build_editable (a .pth pointing at this directory), build_sdist.
"""
import base64
import hashlib
import io
import os
import re
import tarfile
import zipfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODULES = ["demlab_client.py"]
SDIST_FILES = MODULES + ["pyproject.toml", "README.md", "build_backend/demlab_build.py"]


def _project():
    """The [project] table of pyproject.toml (tomllib on 3.11+, else the simple keys only)."""
    path = os.path.join(ROOT, "pyproject.toml")
    try:
        import tomllib
        with open(path, "rb") as f:
            return tomllib.load(f)["project"]
    except ImportError:
        table, out = None, {}
        for line in open(path, encoding="utf-8"):
            line = line.split("#", 1)[0].strip()
            if line.startswith("["):
                table = line.strip("[]")
            elif table == "project" and re.match(r'^[\w-]+\s*=\s*".*"$', line):
                key, value = line.split("=", 1)
                out[key.strip()] = value.strip().strip('"')
        return out


def _names():
    p = _project()
    return p, re.sub(r"[-_.]+", "_", p["name"]), p["version"]


def _metadata(p):
    lines = ["Metadata-Version: 2.1", f"Name: {p['name']}", f"Version: {p['version']}",
             f"Summary: {p.get('description', '')}"]
    if "requires-python" in p:
        lines.append(f"Requires-Python: {p['requires-python']}")
    for extra, deps in p.get("optional-dependencies", {}).items():
        lines.append(f"Provides-Extra: {extra}")
        lines += [f'Requires-Dist: {d}; extra == "{extra}"' for d in deps]
    readme = os.path.join(ROOT, "README.md")
    lines.append("Description-Content-Type: text/markdown")
    return "\n".join(lines) + "\n\n" + open(readme, encoding="utf-8").read()


def _wheel(wheel_directory, files):
    """Writes a py3-none-any wheel of `files` ({archive name: bytes}); returns its file name."""
    p, dist, version = _names()
    info = f"{dist}-{version}.dist-info"
    files = dict(files)
    files[f"{info}/METADATA"] = _metadata(p).encode()
    files[f"{info}/WHEEL"] = (b"Wheel-Version: 1.0\nGenerator: demlab_build\n"
                              b"Root-Is-Purelib: true\nTag: py3-none-any\n")
    record = []
    for name, data in files.items():
        digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
        record.append(f"{name},sha256={digest},{len(data)}")
    record.append(f"{info}/RECORD,,")
    files[f"{info}/RECORD"] = ("\n".join(record) + "\n").encode()
    name = f"{dist}-{version}-py3-none-any.whl"
    with zipfile.ZipFile(os.path.join(wheel_directory, name), "w", zipfile.ZIP_DEFLATED) as z:
        for arcname, data in files.items():
            z.writestr(zipfile.ZipInfo(arcname, date_time=(1980, 1, 1, 0, 0, 0)), data)
    return name


def _read(rel):
    with open(os.path.join(ROOT, rel), "rb") as f:
        return f.read()


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    return _wheel(wheel_directory, {m: _read(m) for m in MODULES})


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    _, dist, _ = _names()
    return _wheel(wheel_directory, {f"{dist}.pth": (ROOT + "\n").encode()})


def build_sdist(sdist_directory, config_settings=None):
    p, dist, version = _names()
    base = f"{dist}-{version}"
    name = base + ".tar.gz"
    with tarfile.open(os.path.join(sdist_directory, name), "w:gz") as t:
        for rel in SDIST_FILES:
            t.add(os.path.join(ROOT, rel), arcname=f"{base}/{rel}")
        pkg_info = _metadata(p).encode()
        ti = tarfile.TarInfo(f"{base}/PKG-INFO")
        ti.size = len(pkg_info)
        t.addfile(ti, io.BytesIO(pkg_info))
    return name
