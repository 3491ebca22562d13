#!/usr/bin/env python3
"""CRAFT's function-size rule (docs/architecture.md): no function body over 100 lines.

A function is a definition that starts at column 0 (clang-format puts every namespace-level
definition there) and ends at the next "}" at column 0; GoogleTest bodies (TEST, TEST_F, TEST_P)
count too. Nested lambdas and local classes belong to their function.

Usage: check_function_length.py [REPO_ROOT]   prints "file:line: NAME is N lines (at most 100)"
                                              for each, exits 1 when there is any
       check_function_length.py --selftest    checks the checker on tiny trees it writes
Standard library only.
"""
import os
import re
import sys
import tempfile

MAX_LINES = 100
FOLDERS = ["src", "models", "datasets", "apps", "bench", "include", "tests", "fuzz", "python"]
START = re.compile(r"^[A-Za-z_].*\(")
NOT_FUNCTION = re.compile(r"^(namespace|struct|class|enum|union|using|typedef|template\s*<[^>]*>\s*$)")


def long_functions(path, limit=MAX_LINES):
    """(line, name, length) of each function of `path` longer than `limit` lines."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    found = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if START.match(line) and not NOT_FUNCTION.match(line) and not line.rstrip().endswith(";"):
            # The signature may wrap; the body opens within a few lines, before any ';'.
            opening = None
            for j in range(i, min(i + 8, len(lines))):
                text = lines[j].rstrip()
                if text.endswith("{"):
                    opening = j
                    break
                if text.endswith(";"):
                    break
            if opening is not None:
                end = opening + 1
                while end < len(lines) and not lines[end].startswith("}"):
                    end += 1
                length = end - i + 1
                if length > limit:
                    found.append((i + 1, line.split("(")[0].split()[-1], length))
                i = end
        i += 1
    return found


def check(root):
    problems = []
    for folder in FOLDERS:
        for base, _, files in os.walk(os.path.join(root, folder)):
            for name in sorted(files):
                if not name.endswith((".cpp", ".h")):
                    continue
                path = os.path.join(base, name)
                for line, function, length in long_functions(path):
                    problems.append("%s:%d: %s is %d lines (at most %d)" %
                                    (os.path.relpath(path, root), line, function, length,
                                     MAX_LINES))
    return problems


def selftest():
    """The checker passes a tree at the limit and names the file and line of one past it."""
    def check_tree(body_lines, signature):
        with tempfile.TemporaryDirectory(prefix="craft-fnlen-") as root:
            os.makedirs(os.path.join(root, "src", "core"))
            body = "".join("  x += %d;\n" % k for k in range(body_lines))
            with open(os.path.join(root, "src", "core", "a.cpp"), "w", encoding="utf-8") as f:
                f.write("// header\n\nnamespace craft {\n\n" + signature + body + "}\n\n}\n")
            return check(root)

    failures = []
    wrapped = "int f(int a,\n      int b) {\n"
    if check_tree(97, wrapped):  # 2 signature lines + 97 + the closing brace: 100
        failures.append("a 100-line function was refused")
    problems = check_tree(98, wrapped)
    if problems != ["src/core/a.cpp:5: f is 101 lines (at most 100)"]:
        failures.append("a 101-line function gave %r" % problems)
    if not check_tree(120, "TEST(Suite, Case) {\n"):
        failures.append("a 121-line test body passed")
    for failure in failures:
        print("selftest: " + failure)
    return 1 if failures else 0


def main(argv):
    if len(argv) > 1 and argv[1] == "--selftest":
        return selftest()
    root = argv[1] if len(argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..")
    problems = check(os.path.abspath(root))
    for problem in problems:
        print(problem)
    if not problems:
        print("function length ok: none over %d lines" % MAX_LINES)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
