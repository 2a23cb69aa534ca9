#!/usr/bin/env python3
"""Converts proto/openapi.yaml to JSON and writes a C++ file that embeds it
(demlab::server::api::openapi_json()). Run by CMake at build time."""
import json
import sys

import yaml

src, dst = sys.argv[1], sys.argv[2]
with open(src, encoding="utf-8") as f:
    doc = yaml.safe_load(f)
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
