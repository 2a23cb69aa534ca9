"""Runs one spec through bench/run_probe into an HDF5 payload, unless that spec already ran there."""
import json
import os
import subprocess
import sys


def run_probe(probe, spec, out_h5):
    """Writes OUT.h5.json and runs `probe` on it; a payload whose stored spec equals `spec` is kept."""
    path = out_h5 + ".json"
    if os.path.exists(out_h5) and os.path.exists(path) and json.load(open(path)) == spec:
        return
    with open(path, "w") as f:
        json.dump(spec, f)
    p = subprocess.run([probe, path, out_h5], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"run_probe failed for {path}:\n{p.stderr[-2000:]}")
