#!/usr/bin/python3
"""Issue 4's figures: the 10,020-disk Series I, II and III (n = 8) runs to 5 % strain.

For each of bench/specs/series_{I,II,III_n8}_10k.json (2 threads, default numerics): wall time,
steps, the constraint's tracking error at the output slices (box means of ~80 disks, 128 slices)
and at the controller's nodes (hat means, spacing ~1 D50), the slab-equilibrium residual, the
neighbour-list rebuilds and the time breakdown. Payloads go to --out (reused when their spec is
unchanged, see probe_run.py).

  /usr/bin/python3 bench/constraint/series_10k.py [--out /tmp/series_10k] [--runs I II III_n8]
                                                 [--probe OTHER_BUILD/bench/run_probe]

--probe runs another build's probe (a side-by-side comparison in one session: alternate the two).
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PROBE = os.path.join(ROOT, "build", "bench", "run_probe")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/series_10k")
    ap.add_argument("--runs", nargs="+", default=["I", "II", "III_n8"])
    ap.add_argument("--probe", default=PROBE)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    print("# " + " ".join(["/usr/bin/python3", "bench/constraint/series_10k.py"] + sys.argv[1:]))
    for name in args.runs:
        spec = os.path.join(ROOT, "bench", "specs", f"series_{name}_10k.json")
        out = os.path.join(args.out, f"series_{name}_10k.h5")
        p = subprocess.run([args.probe, spec, out], capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"run_probe failed for {spec}:\n{p.stderr[-2000:]}")
        s = json.loads(p.stdout)
        t = s["time_breakdown_s"]
        print(f"series_{name}_10k: wall {s['wall_time_s']:.1f} s, steps {s['steps']}, "
              f"rebuilds {s['neighbour_rebuilds_this_attempt']}; tracking at slices max "
              f"{100 * s['max_tracking_error']:.3f} % final {100 * s['final_tracking_error']:.3f} %, "
              f"at nodes max {100 * s['max_node_tracking_error']:.3f} % final "
              f"{100 * s['final_node_tracking_error']:.3f} %; max slab residual "
              f"{s['max_slab_residual']:.2e}")
        print("  time: " + ", ".join(f"{k} {v:.2f} s" for k, v in sorted(t.items())))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
