#!/usr/bin/env python3
"""Converts proto/openapi.yaml to JSON and writes a C++ file that embeds it
(demlab::server::api::openapi_json()). Run by CMake at build time.

The document refers to the request schemas in proto/schemas/ by relative file references; the
served JSON must stand alone, so each referenced file is bundled into components/schemas (named
after the file: experiment.schema.json -> ExperimentRequest) and its references point there. The files'
"$schema" (draft-07) is dropped: OpenAPI 3.1's dialect is JSON Schema 2020-12, and the keywords
they use mean the same in both."""
import json
import os
import sys

import yaml

src, dst = sys.argv[1], sys.argv[2]
with open(src, encoding="utf-8") as f:
    doc = yaml.safe_load(f)
base = os.path.dirname(os.path.abspath(src))
bundled = {}


def component_name(ref):
    stem = os.path.basename(ref).split(".")[0]
    return "".join(part.capitalize() for part in stem.replace("-", "_").split("_")) + "Request"


def internal_refs(node):
    if isinstance(node, dict):
        if isinstance(node.get("$ref"), str) and node["$ref"].startswith("#"):
            yield node["$ref"]
        for v in node.values():
            yield from internal_refs(v)
    elif isinstance(node, list):
        for v in node:
            yield from internal_refs(v)


def bundle(node):
    if isinstance(node, dict):
        ref = node.get("$ref")
        if isinstance(ref, str) and not ref.startswith("#"):
            name = component_name(ref)
            if name not in bundled:
                with open(os.path.join(base, ref), encoding="utf-8") as f:
                    schema = json.load(f)
                schema.pop("$schema", None)
                assert not list(internal_refs(schema)), f"{ref}: internal $refs are not bundled"
                bundled[name] = None  # reserve the name: a file referring to itself
                bundled[name] = bundle(schema)
            node = dict(node, **{"$ref": "#/components/schemas/" + name})
        return {k: bundle(v) for k, v in node.items()}
    if isinstance(node, list):
        return [bundle(v) for v in node]
    return node


doc = bundle(doc)
schemas = doc.setdefault("components", {}).setdefault("schemas", {})
for name, schema in bundled.items():
    assert name not in schemas, f"components/schemas/{name} exists already"
    schemas[name] = schema
text = json.dumps(doc, separators=(",", ":"), sort_keys=False)
delim = "demlab_openapi"
assert ")" + delim not in text
with open(dst, "w", encoding="utf-8") as f:
    f.write("// Generated from proto/openapi.yaml by server/tools/embed_openapi.py. Do not edit.\n")
    f.write("#include <string>\n#include \"api/router.hpp\"\n")
    f.write("namespace demlab::server::api {\n")
    f.write("const std::string& openapi_json() {\n")
    f.write('    static const std::string doc = R"%s(%s)%s";\n' % (delim, text, delim))
    f.write("    return doc;\n}\n}  // namespace demlab::server::api\n")
