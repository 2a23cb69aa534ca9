"""`pip install --no-index` of client/python into a temporary --target directory, then the
installed module is imported from there (not from the checkout) and its public API checked for
docstrings. Exit 0 on success, 77 (skipped) when this Python has no pip.
Usage: pip_install_check.py CLIENT_DIR"""
import importlib.util
import os
import subprocess
import sys
import tempfile

src = os.path.abspath(sys.argv[1])
if importlib.util.find_spec("pip") is None:
    print("pip not installed (Debian package python3-pip): skipped")
    sys.exit(77)

with tempfile.TemporaryDirectory(prefix="demlab-pip-") as tmp:
    target = os.path.join(tmp, "site")
    env = dict(os.environ, PIP_NO_CACHE_DIR="1", PIP_DISABLE_PIP_VERSION_CHECK="1",
               PYTHONDONTWRITEBYTECODE="1", PIP_ROOT_USER_ACTION="ignore")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-index", "--no-deps",
                    "--target", target, src], check=True, env=env, cwd=tmp)
    probe = r"""
import inspect, sys
import demlab_client as m
assert m.__file__.startswith(sys.argv[1]), m.__file__
public = [m.Client, m.DemlabError] + [f for n, f in inspect.getmembers(m.Client, inspect.isfunction)
                                      if not n.startswith("_")]
missing = [f.__qualname__ for f in public if not (f.__doc__ or "").strip()]
assert not missing, "no docstring: " + ", ".join(missing)
print("imported", m.__file__)
"""
    env = dict(os.environ, PYTHONPATH=target, PYTHONDONTWRITEBYTECODE="1")
    subprocess.run([sys.executable, "-c", probe, target], check=True, env=env, cwd=tmp)
    dist = [d for d in os.listdir(target) if d.endswith(".dist-info")]
    assert dist == ["demlab_client-0.1.0.dist-info"], dist
print("python client install ok")
