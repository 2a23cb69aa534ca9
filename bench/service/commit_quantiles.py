#!/usr/bin/python3
"""Prints demlabd's catalog commit figures between two /v1/metrics scrapes.

    commit_quantiles.py LABEL BEFORE.txt AFTER.txt

From the histograms demlab_catalog_transaction_work_seconds (each synced transaction's
statements, before its COMMIT: the writer's CPU), demlab_catalog_commit_seconds (each synced
COMMIT: the WAL append and its fsync) and demlab_catalog_commit_wait_seconds (each acknowledged write, from queueing on the
writer to its group transaction's commit). A quantile is given as the upper bound of the bucket
that holds it ("<= 0.5 ms"), which is what a histogram can say.
"""
import re
import sys

LINE = re.compile(r'^(demlab_catalog_(?:commit|commit_wait|transaction_work)_seconds)_bucket\{le="([^"]+)"\} (\d+)$')


def buckets(path):
    out = {}
    with open(path) as f:
        for line in f:
            m = LINE.match(line.strip())
            if m:
                bound = float("inf") if m.group(2) == "+Inf" else float(m.group(2))
                out.setdefault(m.group(1), []).append((bound, int(m.group(3))))
    return out


def quantile(cumulative, q):
    total = cumulative[-1][1]
    for bound, n in cumulative:
        if n >= q * total:
            return bound
    return float("inf")


def main():
    label, before, after = sys.argv[1:4]
    b, a = buckets(before), buckets(after)
    parts = []
    for name, short in (("demlab_catalog_transaction_work_seconds", "work"),
                        ("demlab_catalog_commit_seconds", "commit"),
                        ("demlab_catalog_commit_wait_seconds", "commit_wait")):
        old = dict(b.get(name, []))
        diff = [(bound, n - old.get(bound, 0)) for bound, n in a.get(name, [])]
        if not diff or diff[-1][1] == 0:
            parts.append(f"{short}: none")
            continue
        p50, p99 = quantile(diff, 0.5), quantile(diff, 0.99)
        parts.append(f"{short} n={diff[-1][1]} p50<={p50 * 1e3:.2f}ms p99<={p99 * 1e3:.2f}ms")
    print(f"server  {label}: " + "  ".join(parts))


if __name__ == "__main__":
    main()
