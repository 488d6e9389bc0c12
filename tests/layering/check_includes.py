#!/usr/bin/env python3
"""The include-direction check of the library's layers (CONTRIBUTING.md, "Layering").

src/ holds one folder per layer; a file may include headers of its own layer or of a
lower one, never of a higher one:

    core < io = stream < methods < procedures < live < sim

A public header (include/imucal/NAME.hpp) belongs to the layer of src/*/NAME.cpp (or
to core when it has no source, like types.hpp). Private headers live in
src/LAYER/ and are included as "LAYER/NAME.hpp"; no public header and no example
includes one. Exits 1 listing every violation as file:line: message.

Usage: check_includes.py ROOT        check the tree at ROOT
       check_includes.py --self-test check that the checker finds planted violations
"""
import os
import re
import sys
import tempfile

RANK = {"core": 0, "io": 1, "stream": 1, "methods": 2, "procedures": 3, "live": 4, "sim": 5}
HEADER_ONLY_CORE = {"types.hpp", "version.hpp", "version.h", "noise_model.hpp"}
UMBRELLA = {"imucal.hpp", "deprecated_names.hpp"}  # include across layers, belong to none
INCLUDE_RE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')


def public_header_layers(root):
    """Layer of each public header, from where its .cpp lives."""
    layers = {}
    src = os.path.join(root, "src")
    for layer in RANK:
        d = os.path.join(src, layer)
        if not os.path.isdir(d):
            continue
        for f in os.listdir(d):
            if f.endswith(".cpp"):
                layers[f[:-4] + ".hpp"] = layer
    return layers


def includes(path):
    with open(path, encoding="utf-8", errors="replace") as fh:
        for n, line in enumerate(fh, 1):
            m = INCLUDE_RE.match(line)
            if m:
                yield n, m.group(1)


def check(root):
    errors = []
    inc = os.path.join(root, "include", "imucal")
    src = os.path.join(root, "src")
    pub_layers = public_header_layers(root)
    headers = sorted(f for f in os.listdir(inc) if f.endswith((".hpp", ".h")))

    def layer_of_public(name, where):
        if name in UMBRELLA:
            return None
        if name in pub_layers:
            return pub_layers[name]
        if name in HEADER_ONLY_CORE:
            return "core"
        errors.append(f"{where}: include/imucal/{name} belongs to no layer: give it a "
                      f"src/<layer>/{name[:-4]}.cpp or list it in HEADER_ONLY_CORE")
        return None

    def target_layer(spec, where):
        """The layer an include names, or None when it is not the library's."""
        if spec.startswith("imucal/"):
            name = spec[len("imucal/"):]
            if not os.path.exists(os.path.join(inc, name)):
                return None
            return layer_of_public(name, where)
        first = spec.split("/", 1)[0]
        if first in RANK and os.path.exists(os.path.join(src, spec)):
            return first
        return None

    def check_edge(where, own, spec, target):
        if target is None or own is None:
            return
        if target != own and RANK[target] >= RANK[own]:
            errors.append(f"{where}: {own} includes \"{spec}\" of layer {target}: a layer may "
                          f"include only its own layer or a lower one "
                          f"(core < io = stream < methods < procedures < live < sim)")

    for h in headers:
        own = layer_of_public(h, f"include/imucal/{h}")
        for n, spec in includes(os.path.join(inc, h)):
            where = f"include/imucal/{h}:{n}"
            if not spec.startswith("imucal/"):
                first = spec.split("/", 1)[0]
                if first in RANK or os.path.exists(os.path.join(src, spec)):
                    errors.append(f"{where}: a public header includes the private header "
                                  f"\"{spec}\" (users cannot include it)")
                continue
            check_edge(where, own, spec, target_layer(spec, where))

    # Every header, public or private, is guarded (included twice it must compile).
    guarded = re.compile(r"^\s*#\s*(pragma\s+once|ifndef\s+\w+)", re.M)
    all_headers = [os.path.join(inc, h) for h in headers]
    for dirpath, _, files in os.walk(src):
        all_headers += [os.path.join(dirpath, f) for f in sorted(files) if f.endswith(".hpp")]
    for path in all_headers:
        with open(path, encoding="utf-8", errors="replace") as fh:
            if not guarded.search(fh.read()):
                errors.append(f"{os.path.relpath(path, root)}: no include guard "
                              f"(#pragma once)")

    if os.path.isdir(os.path.join(inc, "detail")):
        errors.append("include/imucal/detail/: private headers belong in src/<layer>/")

    for entry in sorted(os.listdir(src)):
        p = os.path.join(src, entry)
        if os.path.isfile(p):
            if entry != "CMakeLists.txt":
                errors.append(f"src/{entry}: every source file belongs in a layer folder "
                              f"({', '.join(RANK)})")
            continue
        if entry not in RANK:
            errors.append(f"src/{entry}/: not a layer ({', '.join(RANK)})")
            continue
        for f in sorted(os.listdir(p)):
            if not f.endswith((".cpp", ".hpp")):
                continue
            for n, spec in includes(os.path.join(p, f)):
                where = f"src/{entry}/{f}:{n}"
                if "/" not in spec and os.path.exists(os.path.join(p, spec)):
                    errors.append(f"{where}: include a private header by its layer: "
                                  f"\"{entry}/{spec}\"")
                    continue
                check_edge(where, entry, spec, target_layer(spec, where))

    ex = os.path.join(root, "examples")
    for dirpath, _, files in os.walk(ex):
        for f in sorted(files):
            if not f.endswith((".cpp", ".hpp", ".h", ".c")):
                continue
            path = os.path.join(dirpath, f)
            for n, spec in includes(path):
                first = spec.split("/", 1)[0]
                if first in RANK and os.path.exists(os.path.join(src, spec)):
                    rel = os.path.relpath(path, root)
                    errors.append(f"{rel}:{n}: an example includes the private header "
                                  f"\"{spec}\": use the public API")
    return errors


def self_test():
    with tempfile.TemporaryDirectory() as root:
        def w(rel, text="", guard=True):
            if guard and rel.endswith((".hpp", ".h")):
                text = "#pragma once\n" + text
            p = os.path.join(root, rel)
            os.makedirs(os.path.dirname(p), exist_ok=True)
            with open(p, "w") as fh:
                fh.write(text)
        w("include/imucal/types.hpp")
        w("include/imucal/tilt.hpp", '#include "imucal/types.hpp"\n')
        w("include/imucal/session.hpp", '#include "imucal/tilt.hpp"\n')
        w("src/core/tilt.cpp", '#include "imucal/tilt.hpp"\n#include "core/numeric.hpp"\n')
        w("src/core/numeric.hpp")
        w("src/live/session.cpp", '#include "imucal/session.hpp"\n#include "core/numeric.hpp"\n')
        w("examples/cli/main.cpp", '#include "imucal/session.hpp"\n')
        clean = check(root)
        assert clean == [], clean
        # Plant one violation of each kind.
        w("src/core/tilt.cpp", '#include "imucal/session.hpp"\n')          # core -> live
        w("include/imucal/tilt.hpp", '#include "core/numeric.hpp"\n')      # public -> private
        w("examples/cli/main.cpp", '#include "core/numeric.hpp"\n')        # example -> private
        w("src/flat.cpp")                                                  # outside a layer
        w("src/live/session.cpp", '#include "numeric.hpp"\n')
        w("src/live/numeric.hpp")                                          # unqualified private
        w("src/live/unguarded.hpp", "int x;\n", guard=False)              # no include guard
        found = check(root)
        wanted = ["src/core/tilt.cpp:1: core includes", "include/imucal/tilt.hpp:2: a public",
                  "examples/cli/main.cpp:1: an example", "src/flat.cpp:",
                  "src/live/session.cpp:1: include a private header by its layer",
                  "src/live/unguarded.hpp: no include guard"]
        for want in wanted:
            assert any(e.startswith(want) for e in found), (want, found)
    print("self-test: the checker finds each planted violation")
    return 0


def main(argv):
    if len(argv) == 2 and argv[1] == "--self-test":
        return self_test()
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    errors = check(argv[1])
    for e in errors:
        print(e)
    if errors:
        print(f"{len(errors)} include(s) break the layering (CONTRIBUTING.md, \"Layering\")")
        return 1
    print("layering: every include goes to the same or a lower layer")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
