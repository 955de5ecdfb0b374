#!/usr/bin/env python3
"""One naming scheme for member functions (docs/architecture.md, "Names"), checked on every header.

    naming_test.py SOURCE_DIR    exit 1 listing every member function named the other way

A class that derives from a Qt class (or declares Q_OBJECT) names its member functions in Qt's
camelCase, as the virtuals it overrides are (paintEvent, setRunning); every other class, in every
layer and in the app's plain classes too, in snake_case (start_recording). An operation that passes
from one to the other keeps its words: MainWindow::startRecording calls
WorkbenchModel::start_recording. Before the tree, the checker proves itself on headers of its own
with one wrong name of each kind, which it must find.
"""
import os
import re
import sys
import tempfile

FOLDERS = ["base", "engine", "telemetry", "plant", "reference", "runtime", "app", "widgets"]
NOT_NAMES = {"operator", "if", "for", "while", "switch", "return", "sizeof", "decltype", "static_cast",
             "alignas", "noexcept", "requires"}


def body_of(text, start):
    """The text between the brace at text[start - 1] and its match."""
    depth, i = 1, start
    while depth and i < len(text):
        depth += {"{": 1, "}": -1}.get(text[i], 0)
        i += 1
    return text[start:i - 1]


def member_functions(body):
    """Names declared as member functions at the class's own level (nested bodies dropped)."""
    flat = body
    while True:  # drop inline bodies and nested classes, innermost first
        shorter = re.sub(r"\{[^{}]*\}", ";", flat)
        if shorter == flat:
            break
        flat = shorter
    flat = re.sub(r"\([^()]*\)", "()", flat)  # parameter lists: nothing in them is a member
    for statement in re.split(r"[;]|\b(?:public|private|protected|signals|slots|Q_SIGNALS|Q_SLOTS)\s*:", flat):
        statement = statement.split("=")[0]  # a default member initializer's call is no member
        m = re.search(r"(?<![:\w~])([a-z]\w*)\s*\(\)", statement)
        if m and m.group(1) not in NOT_NAMES:
            yield m.group(1)


def violations(root, counts=None):
    found = []
    for folder in FOLDERS:
        for dirpath, _, files in os.walk(os.path.join(root, folder)):
            for name in sorted(files):
                if not name.endswith(".h"):
                    continue
                path = os.path.join(dirpath, name)
                text = re.sub(r"//[^\n]*", "", open(path, encoding="utf-8").read())
                for m in re.finditer(r"\b(class|struct)\s+(\w+)(?:\s+final)?\s*(:[^{;()]*)?\{", text):
                    body = body_of(text, m.end())
                    qt = bool(re.search(r"\bQ[A-Z]\w*", m.group(3) or "")) or "Q_OBJECT" in body
                    functions = list(member_functions(body))
                    if counts is not None:
                        counts[0] += 1
                        counts[1] += len(functions)
                    for fn in functions:
                        snake = "_" in fn.strip("_")
                        camel = re.search(r"[a-z0-9][A-Z]", fn) is not None
                        if qt and snake:
                            found.append(f"{os.path.relpath(path, root)}: {m.group(2)}::{fn}: a Qt class's member, "
                                         "so camelCase")
                        elif not qt and camel:
                            found.append(f"{os.path.relpath(path, root)}: {m.group(2)}::{fn}: not a Qt class's "
                                         "member, so snake_case")
    return found


def self_check():
    """The checker must find one wrong name of each kind, and pass the right ones."""
    with tempfile.TemporaryDirectory() as root:
        os.makedirs(os.path.join(root, "app"))
        os.makedirs(os.path.join(root, "engine"))
        with open(os.path.join(root, "app", "view.h"), "w") as f:
            f.write("class View : public QWidget {\n Q_OBJECT\n public:\n  void setRunning(bool on);\n"
                    "  int start_recording(const char* p) { return run(p); }\n"
                    " protected:\n  void paintEvent(QPaintEvent*) override;\n};\n"
                    "class Model {\n public:\n  void start_recording();\n  double limit = std::nan(\"\");\n"
                    "  struct Row { int rowCount() const; };\n};\n")
        with open(os.path.join(root, "engine", "core.h"), "w") as f:
            f.write("struct Core {\n  double stepOnce(double dt) noexcept;\n  Core() = default;\n"
                    "  double value() const { return std::numeric_limits<double>::quiet_NaN(); }\n};\n")
        found = sorted(violations(root))
        expected = sorted([
            "app/view.h: View::start_recording: a Qt class's member, so camelCase",
            "app/view.h: Row::rowCount: not a Qt class's member, so snake_case",
            "engine/core.h: Core::stepOnce: not a Qt class's member, so snake_case",
        ])
        if found != expected:
            print("naming_test: the checker itself is wrong:\n  found    " + "\n           ".join(found) +
                  "\n  expected " + "\n           ".join(expected))
            return False
    return True


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    if not self_check():
        return 1
    counts = [0, 0]
    found = violations(sys.argv[1], counts)
    for v in found:
        print(v)
    if found:
        print(f"naming_test: {len(found)} member functions named against the scheme")
        return 1
    print(f"naming_test: the {counts[1]} member functions of {counts[0]} classes keep to the naming scheme")
    return 0


if __name__ == "__main__":
    sys.exit(main())
