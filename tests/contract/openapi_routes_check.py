#!/usr/bin/python3
"""proto/openapi.yaml parses as YAML, and its paths are exactly the router's routes.

The router (server/api/router.cpp) names every route it serves in `route_name = "/v1/..."`; an
OpenAPI path that is not routed, or a route missing from the contract, fails the check.
Usage: openapi_routes_check.py OPENAPI.yaml ROUTER.cpp
"""
import re
import sys

import yaml

PARAMETER_KEYS = {"name", "in", "required", "schema", "description", "style", "explode",
                  "deprecated", "example", "examples", "allowReserved", "allowEmptyValue"}


def main(openapi_file, router_file):
    with open(openapi_file, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    paths = doc.get("paths", {})
    problems = []
    for path, item in paths.items():
        for method, op in item.items():
            if method == "parameters":
                continue
            # A flow mapping with an unquoted ", " splits into extra keys: every operation
            # must be a mapping holding responses.
            if not isinstance(op, dict) or "responses" not in op:
                problems.append(f"{method.upper()} {path}: not an operation with responses")
            for p in op.get("parameters", []) if isinstance(op, dict) else []:
                unknown = set(p) - PARAMETER_KEYS if isinstance(p, dict) and "$ref" not in p else set()
                if unknown:
                    problems.append(f"{method.upper()} {path}: parameter {p.get('name')} has "
                                    f"unknown keys {sorted(unknown)}")
    with open(router_file, encoding="utf-8") as f:
        routed = set(re.findall(r'route_name = "(/v1/[^"]+)"', f.read()))
    documented = set(paths)
    for r in sorted(routed - documented):
        problems.append(f"routed but not in the contract: {r}")
    for d in sorted(documented - routed):
        problems.append(f"in the contract but not routed: {d}")
    for p in problems:
        print(p)
    print(f"{len(documented)} paths documented, {len(routed)} routed, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
