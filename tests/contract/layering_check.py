#!/usr/bin/python3
"""The include layering of the sources (docs/architecture.md, "Layers"), checked from the files:

- src/ and client/ include nothing of server/ (the CLI and the core never link the daemon);
- inside server/, a directory includes only its own layer and those below it:
  common, metrics < catalog < jobs, ops < api < http < the daemon's own files (server/*.cpp);
- only server/catalog/ talks to SQLite (<sqlite3.h>).

Prints every edge it counted, then the violations; exits 1 when there is one.
Usage: layering_check.py REPOSITORY_ROOT
"""
import os
import re
import sys
from collections import Counter

SERVER_LAYERS = {"common": 0, "metrics": 0, "catalog": 1, "jobs": 2, "ops": 2, "api": 3,
                 "http": 4, "": 5}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]', re.M)


def sources(root, top):
    for d, _, files in os.walk(os.path.join(root, top)):
        if "node_modules" in d:
            continue
        for f in files:
            if f.endswith((".cpp", ".hpp", ".h")):
                yield os.path.join(d, f)


def includes(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        return INCLUDE.findall(f.read())


def server_dir(root, path):
    rel = os.path.relpath(path, os.path.join(root, "server"))
    head = rel.split(os.sep)[0]
    return head if os.sep in rel else ""


def check(root):
    edges, bad = Counter(), []
    for top in ("src", "client"):
        for path in sources(root, top):
            for kind, inc in includes(path):
                head = inc.split("/")[0]
                if kind == '"' and (head in ("server", "..") or (head in SERVER_LAYERS and head
                                                                  and "/" in inc)):
                    bad.append(f"{os.path.relpath(path, root)} includes server's {inc}")
                if inc == "sqlite3.h":
                    bad.append(f"{os.path.relpath(path, root)} includes <sqlite3.h>")
    for path in sources(root, "server"):
        here = server_dir(root, path)
        if here not in SERVER_LAYERS:
            if here not in ("tools",):  # build-time scripts, no C++ layer
                bad.append(f"server/{here}/ has no layer in layering_check.py's SERVER_LAYERS")
            continue
        for kind, inc in includes(path):
            if inc == "sqlite3.h" and here != "catalog":
                bad.append(f"{os.path.relpath(path, root)} includes <sqlite3.h>: only "
                           "server/catalog talks to SQLite")
            head = inc.split("/")[0]
            if kind == '"' and head in ("server", ".."):
                bad.append(f"{os.path.relpath(path, root)} includes {inc}: name it from server/")
                continue
            if kind != '"' or "/" not in inc or head not in SERVER_LAYERS or not head:
                continue
            edges[(here or "(daemon)", head)] += 1
            if SERVER_LAYERS[head] > SERVER_LAYERS[here]:
                bad.append(f"{os.path.relpath(path, root)} ({here or 'daemon'}) includes {inc}, "
                           "a layer above it")
    return edges, bad


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    edges, bad = check(root)
    for (a, b), n in sorted(edges.items()):
        print(f"server/{a} -> {b}: {n}")
    if sum(edges.values()) < 50:
        bad.append(f"only {sum(edges.values())} include edges inside server/ found under {root}: "
                   "is it the repository root?")
    for b in bad:
        print("violation:", b)
    print(f"{len(bad)} violations")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
