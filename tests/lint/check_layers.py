#!/usr/bin/env python3
"""Fails when a project include points up the layers of docs/architecture.md ("Layers").

Every C++ file of the repository belongs to a layer by its directory (the table below, the
same as the drawing). A file may include headers of its own layer and of the layers it is
allowed to see, never of a layer above it: the core never knows DDS, the simulator or the
vehicle; the transport never knows a node; nothing but tests and benches includes the test
oracles (`testing/` directories) or the test harness. A directory missing from the table is
an error too, so that a new component is placed on the drawing when it is added.

Usage: check_layers.py REPO_ROOT
"""
import os
import re
import sys

# Layers, bottom to top, with the directories they hold (longest prefix wins).
LAYERS = {
    "foundation": ["components/common"],
    "core": ["components/codec", "components/detection", "components/mapping", "components/trajectory",
             "components/planning", "components/semantics", "components/clip",
             "components/lockstep", "components/mission", "components/explorer",
             "components/ftu", "components/record", "components/view"],
    "world": ["sim/scene", "sim/render", "sim/vehicle", "sim/eval", "sim/oracle", "sim/core",
              "platform/voxl"],
    "messages": ["idl", "sage_msgs"],
    "transport": ["components/transport"],
    "process": ["components/process"],
    "nodes": ["components/explorer_node", "components/clip_node", "components/detector_node",
              "components/mapping_dds", "components/record_node", "components/view_node",
              "components/cli", "sim/node", "platform/voxl_node"],
    "tools": ["bench", "tests", "deploy/security", "tools"],
}

# What each layer may include besides itself.
ALLOWED = {
    "foundation": set(),
    "core": {"foundation"},
    "world": {"foundation", "core"},
    "messages": set(),
    "transport": {"foundation", "core", "messages"},
    "process": {"foundation"},
    "nodes": {"foundation", "core", "messages", "transport", "process"},
    "tools": set(LAYERS),
}

# Where a node (or a world backend) composes a world, each with its reason; any other
# include of sim/ or platform/ from outside them and the tools fails.
EXCEPTIONS = [
    # The CLIP server offers the simulation oracle encoder (SIMULATED perception) beside
    # LibTorch; it is injected into the core from here (components/clip never sees sim/).
    ("components/clip_node/", "sim/oracle/"),
    ("components/clip_node/", "sim/scene/"),
    # Likewise the detector's oracle backend (SIMULATED perception).
    ("components/detector_node/", "sim/oracle/"),
    ("components/detector_node/", "sim/scene/"),
    # The fake VOXL is the simulator behind Starling 2 MPA pipes (a test device).
    ("platform/voxl/fake/", "sim/core/"),
    ("platform/voxl/fake/", "sim/eval/"),
    # The simulator's and the vehicle's processes are nodes over their own world's core.
    ("sim/node/", "sim/"),
    ("platform/voxl_node/", "platform/voxl/"),
]

INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')
SOURCES = (".h", ".hpp", ".cc", ".cpp")
SKIP_DIRS = {".git", "build", "docs", "node_modules"}


def layer_of(path):
    best = None
    for layer, prefixes in LAYERS.items():
        for p in prefixes:
            if path == p or path.startswith(p + "/"):
                if best is None or len(p) > len(best[1]):
                    best = (layer, p)
    return best[0] if best else None


def is_test_code(path):
    name = os.path.basename(path)
    return (name.endswith("_test.cc") or name.endswith("_bench.cc") or
            "/testing/" in path or layer_of(path) == "tools")


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else ".")
    bad = []
    files = 0
    for dirpath, dirnames, filenames in os.walk(root):
        rel_dir = os.path.relpath(dirpath, root)
        dirnames[:] = [d for d in dirnames
                       if d not in SKIP_DIRS and not (rel_dir == "." and d.startswith("build"))]
        for f in filenames:
            if not f.endswith(SOURCES):
                continue
            path = os.path.normpath(os.path.join(rel_dir, f))
            src = layer_of(path)
            if src is None:
                bad.append(f"{path}: its directory is in no layer (add it to {__file__} "
                           "and to the drawing in docs/architecture.md)")
                continue
            files += 1
            with open(os.path.join(root, path), errors="replace") as fh:
                for n, line in enumerate(fh, 1):
                    m = INCLUDE.match(line)
                    if not m or "/" not in m.group(1):
                        continue
                    inc = m.group(1)
                    dst = layer_of(inc)
                    if dst is None:
                        continue  # a header beside the file or a generated one
                    where = f"{path}:{n}: includes {inc}"
                    if ("/testing/" in inc or inc.startswith("tests/")) and not is_test_code(path):
                        bad.append(f"{where} (a test oracle / harness in production code)")
                        continue
                    if dst == src or dst in ALLOWED[src]:
                        continue
                    if any(path.startswith(a) and inc.startswith(b) for a, b in EXCEPTIONS):
                        continue
                    if is_test_code(path) and src != "tools":
                        # A component's own tests may use the layers its tests need
                        # (the harness, the transport for a node's tests) but not the world.
                        if dst in ("tools", "transport", "messages", "process"):
                            continue
                    bad.append(f"{where} ({src} -> {dst} points up or sideways)")
    if bad:
        print("layering violations (docs/architecture.md, Layers):", file=sys.stderr)
        for b in bad:
            print("  " + b, file=sys.stderr)
        return 1
    print(f"checked {files} files: every include points down the layers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
