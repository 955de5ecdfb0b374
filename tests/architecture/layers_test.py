#!/usr/bin/env python3
"""The layers of docs/architecture.md, checked on every include of the sources.

    layers_test.py SOURCE_DIR            checks the tree; exit 1 listing every include that
                                         crosses a layer the wrong way
    layers_test.py SOURCE_DIR --graph    prints the include graph between the pieces

Each file belongs to the piece of its folder (the longest prefix below wins). A piece may
include its own headers and those of the pieces it may use, and the system headers of the
libraries it may use; nothing else. Before the tree, the checker proves itself on a small tree
of its own with one wrong include of each kind, which it must find.
"""
import os
import re
import sys
import tempfile

PIECES = [  # (folder, piece), longest folders first: every folder is a piece
    ("base", "base"),
    ("engine", "engine"),
    ("telemetry", "telemetry"),
    ("plant/link", "link"),
    ("plant", "plant"),
    ("reference", "reference"),
    ("runtime", "runtime"),
    ("widgets", "widgets"),
    ("app", "app"),
]

# The pieces each piece may include (besides itself).
MAY_USE = {
    "base": set(),
    "engine": {"base"},
    "telemetry": set(),
    "plant": {"base"},
    "reference": {"plant", "base"},
    "link": {"plant", "base"},
    "runtime": {"engine", "telemetry", "plant", "reference", "link", "base"},
    "widgets": {"engine", "telemetry", "base"},
    "app": {"base", "engine", "telemetry", "plant", "reference", "link", "runtime", "widgets", "app"},
}

# Third-party headers, by the pattern of their include, and the pieces that may include them.
LIBRARIES = [
    ("Qt", re.compile(r"^(Q[A-Za-z]+|Qt[A-Za-z]+/.*|qwt_.*)$"), {"widgets", "app"}),
    ("Eigen", re.compile(r"^Eigen/"), {"engine", "reference", "runtime", "widgets", "app"}),
    ("ODE", re.compile(r"^ode/"), {"plant"}),
    ("libsodium", re.compile(r"^sodium"), {"link"}),
    ("Ipopt", re.compile(r"^(Ip[A-Z].*|coin/.*)$"), {"reference"}),
]

INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def piece_of(path):
    for folder, piece in PIECES:
        if path == folder or path.startswith(folder + "/"):
            return piece
    return None


def sources(root):
    for folder in ("base", "engine", "telemetry", "plant", "reference", "runtime", "widgets", "app"):
        for directory, _, names in os.walk(os.path.join(root, folder)):
            for name in sorted(names):
                if name.endswith((".h", ".cc")):
                    full = os.path.join(directory, name)
                    yield os.path.relpath(full, root), full


def includes(full):
    with open(full, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            m = INCLUDE.match(line)
            if m:
                yield number, m.group(1), m.group(2)


def resolve(root, path, target):
    """The repository path a quoted include names, as the compiler looks for it: beside the
    including file first, then from the top; None for what is not in the tree (generated or
    third-party headers)."""
    beside = os.path.normpath(os.path.join(os.path.dirname(path), target))
    if os.path.isfile(os.path.join(root, beside)):
        return beside
    if os.path.isfile(os.path.join(root, target)):
        return target
    return None


def check(root):
    """Every wrong include of the tree at root, as messages, and the graph between pieces."""
    problems, graph = [], {}
    for path, full in sources(root):
        piece = piece_of(path)
        for number, kind, target in includes(full):
            where = f"{path}:{number}: {piece} includes {target}"
            named = resolve(root, path, target) if kind == '"' else None
            if named is not None and piece_of(named) is not None:
                other = piece_of(named)
                if other != piece:
                    graph.setdefault(piece, {}).setdefault(other, 0)
                    graph[piece][other] += 1
                if other != piece and other not in MAY_USE[piece]:
                    problems.append(f"{where}, of the {other} layer, which {piece} may not use")
                continue
            if named is not None:
                continue  # a test's or a tool's own header
            for library, pattern, users in LIBRARIES:
                if pattern.match(target) and piece not in users:
                    problems.append(f"{where}: {library} is not for the {piece} layer")
    return problems, graph


def self_test():
    """The checker on a tree with one wrong include of each kind: it must report exactly those."""
    wrong = {
        "plant/a.h": '#include "engine/ctrnn.h"\n',  # the plant reaching into the engine
        "engine/b.cc": '#include "runtime/session.h"\n',  # the engine into the runtime
        "widgets/c.h": '#include "runtime/experiment.h"\n',  # widgets into the runtime
        "plant/link/d.cc": '#include "reference/reflex.h"\n',  # the link into the oracle
        "base/e.h": "#include <Eigen/Core>\n",  # the base on Eigen
        "engine/f.cc": "#include <QString>\n",  # Qt in the engine
        "plant/g.cc": "#include <sodium.h>\n",  # libsodium outside the link
        "plant/link/k.cc": '#include "../../reference/reflex.h"\n',  # a relative path into the oracle
        "widgets/l.cc": '#include "qwt_plot.h"\n#include "sodium.h"\n',  # quoted: Qwt may, libsodium not
    }
    right = {
        "runtime/h.cc": '#include "plant/link/link_plant.h"\n#include <Eigen/Core>\n',
        "widgets/i.cc": '#include "telemetry/telemetry.h"\n#include <qwt_plot.h>\n',
        "reference/j.cc": '#include "plant/plant.h"\n#include <IpIpoptApplication.hpp>\n',
        "reference/reflex.h": "",
        "engine/ctrnn.h": "",
        "runtime/session.h": "",
        "runtime/experiment.h": "",
        "plant/link/link_plant.h": "",
        "plant/plant.h": "",
        "telemetry/telemetry.h": "",
    }
    with tempfile.TemporaryDirectory() as root:
        for path, text in {**wrong, **right}.items():
            os.makedirs(os.path.dirname(os.path.join(root, path)), exist_ok=True)
            with open(os.path.join(root, path), "w", encoding="utf-8") as f:
                f.write(text)
        problems, _ = check(root)
    found = {p.split(":")[0] for p in problems}
    if found != set(wrong) or len(problems) != len(wrong):
        print("layers_test: the checker itself is wrong; on its own tree it reported:", file=sys.stderr)
        for p in problems:
            print("  " + p, file=sys.stderr)
        print("expected one problem in each of: " + ", ".join(sorted(wrong)), file=sys.stderr)
        return False
    return True


def main(argv):
    if len(argv) < 2 or not os.path.isdir(os.path.join(argv[1], "engine")):
        print("usage: layers_test.py SOURCE_DIR [--graph]", file=sys.stderr)
        return 2
    problems, graph = check(argv[1])
    if "--graph" in argv[2:]:
        for piece in sorted(graph):
            for other, count in sorted(graph[piece].items()):
                print(f"{piece:10} -> {other:10} {count}")
        return 0
    if not self_test():
        return 1
    for p in problems:
        print(p)
    if problems:
        print(f"layers_test: {len(problems)} include(s) cross a layer the wrong way (docs/architecture.md)")
        return 1
    print(f"layers_test: every include of {len(list(sources(argv[1])))} files keeps to its layer")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
