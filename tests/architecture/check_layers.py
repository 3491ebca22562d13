#!/usr/bin/env python3
"""CRAFT's layer check (docs/architecture.md): every #include "..." between modules goes down the
layer order, and names a module the including one declares in its CMakeLists.txt DEPENDS; every
module's code is in its folder's namespace; no module file is over MAX_FILE_LINES lines; and
docs/architecture.md's layer table and drawing are the ones this check derives from the code.

Usage: check_layers.py [REPO_ROOT]        prints one line per violation, "file:line: ...", and
                                          exits 1 when there is any; 0 otherwise.
       check_layers.py --draw [REPO_ROOT] prints the drawing and the table that
                                          docs/architecture.md holds, drawn from the DEPENDS.
Standard library only.
"""
import os
import re
import sys

# Bottom first. A module may include the modules before it, never one after it.
LAYERS = ["core", "domain", "hdf5", "recorder", "signals", "models", "estimator", "policy", "runtime", "datasets",
          "export", "distributed", "train", "sim", "viz", "rollout", "demo"]
# What serves any robot names no simulator: the runtime, the export and the public header take
# the robot from the runs and the bundle (sim sits above them, and these words stay out too).
ROBOT_AGNOSTIC = ["src/runtime", "src/export", "src/recorder", "include/craft"]
SIMULATOR_WORDS = re.compile(r"\bsim::|\bsimulat(or|ed|ion)\b|unscrew_sim|UnscrewSim")
# Folders of each module, relative to the repo root.
FOLDERS = {name: "src/" + name for name in LAYERS}
FOLDERS.update({"models": "models", "datasets": "datasets"})
# The robot libraries' public headers, one per library.
PUBLIC_HEADERS = {"include/craft/runtime.h": "runtime", "include/craft/recorder.h": "recorder"}
# Top-level consumers: they may include any module and no module may include them.
CONSUMERS = {"apps": "apps", "tests": "tests", "bench": "bench", "fuzz": "fuzz",
             "python": "python"}

# The namespace of each module's code: craft::<its folder>; core and domain, the vocabulary
# every layer shares, are plain craft.
NAMESPACES = {name: "craft::" + name for name in LAYERS}
NAMESPACES.update({"core": "craft", "domain": "craft", "export": "craft::exporting"})  # a keyword
NAMESPACE = re.compile(r"^namespace\s+(craft(?:::\w+)*)\s*\{")
FORWARD_DECLARATION = re.compile(r"^\s*(class|struct)\s+\w+\s*;\s*$")

# A module file longer than this holds more than one job: split it by job.
MAX_FILE_LINES = 800
ARCHITECTURE_DOC = "docs/architecture.md"

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')
CMAKE_MODULE = re.compile(r"craft_module\(\s*(\w+)(.*?)\)", re.S)


def module_of(path):
    """The module a repo-relative path belongs to, or None."""
    if path in PUBLIC_HEADERS:
        return PUBLIC_HEADERS[path]
    for name, folder in FOLDERS.items():
        if path.startswith(folder + "/"):
            return name
    for folder, name in CONSUMERS.items():
        if path.startswith(folder + "/"):
            return name
    return None


def resolve(root, including, target):
    """The repo-relative path an #include "target" in `including` finds, or None."""
    for base in (os.path.dirname(including), "src", "", "include"):
        candidate = os.path.normpath(os.path.join(base, target))
        if os.path.isfile(os.path.join(root, candidate)):
            return candidate
    return None


def declared_depends(root):
    """{module: set of DEPENDS} from each module folder's craft_module() call."""
    declared = {}
    for name, folder in FOLDERS.items():
        path = os.path.join(root, folder, "CMakeLists.txt")
        if not os.path.isfile(path):
            continue
        text = open(path, encoding="utf-8").read()
        match = CMAKE_MODULE.search(text)
        if match:
            words = match.group(2).split()
            deps = set()
            if "DEPENDS" in words:
                for word in words[words.index("DEPENDS") + 1:]:
                    if word.isupper():
                        break
                    deps.add(word)
            declared[name] = deps
        else:  # a hand-written target (runtime): its craft_* link names
            declared[name] = (set(re.findall(r"\bcraft_(\w+)\b", text)) & set(LAYERS)) - {name}
    return declared


def check(root):
    problems = []
    rank = {name: i for i, name in enumerate(LAYERS)}
    declared = declared_depends(root)
    for name, deps in declared.items():
        for dep in sorted(deps):
            if dep not in rank:
                problems.append(f"{FOLDERS[name]}/CMakeLists.txt: DEPENDS names '{dep}', "
                                f"which is not a module ({', '.join(LAYERS)})")
            elif rank[dep] >= rank[name]:
                problems.append(f"{FOLDERS[name]}/CMakeLists.txt: DEPENDS names '{dep}', "
                                f"a layer at or above '{name}'")
    scanned = set(FOLDERS.values()) | {"include/craft"} | set(CONSUMERS)
    for top in sorted(scanned):
        for dirpath, _, files in os.walk(os.path.join(root, top)):
            for file in sorted(files):
                if not file.endswith((".h", ".cpp")):
                    continue
                path = os.path.relpath(os.path.join(dirpath, file), root)
                source = module_of(path)
                if source is None:
                    continue
                with open(os.path.join(root, path), encoding="utf-8") as handle:
                    for number, line in enumerate(handle, 1):
                        match = INCLUDE.match(line)
                        if not match:
                            continue
                        resolved = resolve(root, path, match.group(1))
                        target = module_of(resolved) if resolved else None
                        if target is None or target == source:
                            continue
                        where = f"{path}:{number}: includes \"{match.group(1)}\""
                        if target in CONSUMERS.values():
                            problems.append(f"{where}, which is in {target}/ (nothing may)")
                        elif source in CONSUMERS.values():
                            continue
                        elif rank[target] > rank[source]:
                            problems.append(f"{where}: module '{source}' includes '{target}', "
                                            "a layer above it")
                        elif target not in declared.get(source, set()):
                            problems.append(f"{where}: module '{source}' includes '{target}', "
                                            f"which {FOLDERS[source]}/CMakeLists.txt does not "
                                            "list in DEPENDS")
    problems.extend(simulator_mentions(root))
    problems.extend(namespace_mismatches(root))
    problems.extend(long_files(root))
    problems.extend(undocumented_layers(root, declared))
    return problems


def module_files(root):
    """(repo-relative path, module) of every .h and .cpp of the modules, sorted."""
    for top in sorted(set(FOLDERS.values()) | {"include/craft"}):
        for dirpath, _, files in sorted(os.walk(os.path.join(root, top))):
            for file in sorted(files):
                path = os.path.relpath(os.path.join(dirpath, file), root)
                if file.endswith((".h", ".cpp")) and module_of(path) is not None:
                    yield path, module_of(path)


def long_files(root):
    """Each module file over MAX_FILE_LINES lines."""
    problems = []
    for path, _ in module_files(root):
        with open(os.path.join(root, path), encoding="utf-8") as handle:
            count = sum(1 for _ in handle)
        if count > MAX_FILE_LINES:
            problems.append(f"{path}:1: {count} lines, expected at most {MAX_FILE_LINES}: split "
                            "it by job")
    return problems


def direct_depends(declared):
    """{module: its DEPENDS less those that another of them already brings}, the edges the
    drawing shows."""
    def below(module, seen):
        for dep in declared.get(module, ()):
            if dep not in seen:
                seen.add(dep)
                below(dep, seen)
        return seen
    direct = {}
    for module in LAYERS:
        deps = declared.get(module, set())
        implied = set()
        for dep in deps:
            implied |= below(dep, set())
        direct[module] = sorted(deps - implied, key=LAYERS.index)
    return direct


def drawing(declared):
    """The mermaid drawing of the layers (each module above the ones it builds on) and the
    order table, two blocks of lines as docs/architecture.md holds them."""
    lines = ["```mermaid", "flowchart BT"]
    for module, deps in direct_depends(declared).items():
        lines += [f"  {dep} --> {module}" for dep in deps]
    robot = {"runtime"}
    pending = ["runtime"]
    while pending:
        for dep in declared.get(pending.pop(), ()):
            if dep not in robot:
                robot.add(dep)
                pending.append(dep)
    lines.append('  subgraph craft_runtime ["craft_runtime: what a robot links"]')
    lines += [f"    {m}" for m in LAYERS if m in robot]
    lines += ["  end", "```"]
    table = ["| # | module | folder | builds on (DEPENDS) |", "|---|---|---|---|"]
    for i, module in enumerate(LAYERS, 1):
        folder = f"`{FOLDERS[module]}`"
        header = [h for h, m in PUBLIC_HEADERS.items() if m == module]
        folder += "".join(f", `{h}`" for h in header)
        deps = ", ".join(sorted(declared.get(module, ()), key=LAYERS.index)) or "-"
        table.append(f"| {i} | {module} | {folder} | {deps} |")
    return [lines, table]


def undocumented_layers(root, declared):
    """Where docs/architecture.md's drawing and table differ from drawing(declared)."""
    path = os.path.join(root, ARCHITECTURE_DOC)
    if not os.path.isfile(path):
        return []
    doc = open(path, encoding="utf-8").read().split("\n")
    problems = []
    for expected in drawing(declared):
        if any(doc[i:i + len(expected)] == expected for i in range(len(doc))):
            continue
        first = next((i for i, line in enumerate(doc) if line == expected[0]), None)
        if first is None:
            problems.append(f"{ARCHITECTURE_DOC}:1: expected the layers drawn from the code, "
                            f"found no line \"{expected[0]}\" (check_layers.py --draw prints them)")
            continue
        for offset, line in enumerate(expected):
            found = doc[first + offset] if first + offset < len(doc) else "(end of file)"
            if found != line:
                problems.append(f"{ARCHITECTURE_DOC}:{first + offset + 1}: expected the layers "
                                f"drawn from the code, \"{line}\", found \"{found}\" "
                                "(check_layers.py --draw prints them)")
                break
    return problems


def in_namespace(namespace, expected):
    """Plain craft (core, domain) admits no other module's namespace under it."""
    return namespace == expected or (expected != "craft" and namespace.startswith(expected + "::"))


def only_forward_declarations(lines, opening):
    """Whether the namespace block opened at lines[opening] declares nothing but class names
    (a forward declaration of a lower module's type)."""
    for line in lines[opening + 1:]:
        if line.startswith("}"):
            return True
        if line.strip() and not FORWARD_DECLARATION.match(line):
            return False
    return False


def namespace_mismatches(root):
    """Each top-level namespace of a module's file that is not its module's."""
    problems = []
    for path, module in module_files(root):
        expected = NAMESPACES[module]
        with open(os.path.join(root, path), encoding="utf-8") as handle:
            lines = handle.read().split("\n")
        for number, line in enumerate(lines, 1):
            match = NAMESPACE.match(line)
            if not match or in_namespace(match.group(1), expected):
                continue
            if only_forward_declarations(lines, number - 1):
                continue
            problems.append(f"{path}:{number}: namespace {match.group(1)} in module "
                            f"'{module}', expected {expected} (its folder's name)")
    return problems


def simulator_mentions(root):
    """Each line of the robot-agnostic folders that names the simulator."""
    problems = []
    for folder in ROBOT_AGNOSTIC:
        for dirpath, _, files in os.walk(os.path.join(root, folder)):
            for file in sorted(files):
                path = os.path.relpath(os.path.join(dirpath, file), root)
                with open(os.path.join(root, path), encoding="utf-8") as handle:
                    for number, line in enumerate(handle, 1):
                        if SIMULATOR_WORDS.search(line):
                            problems.append(f"{path}:{number}: names the simulator in {folder}/, "
                                            "which serves any robot: take the robot from the "
                                            "runs and the bundle")
    return problems


def main():
    args = sys.argv[1:]
    draw = bool(args) and args[0] == "--draw"
    if draw:
        args = args[1:]
    root = os.path.abspath(args[0] if args else os.path.join(os.path.dirname(__file__), "..", ".."))
    if draw:
        print("\n\n".join("\n".join(block) for block in drawing(declared_depends(root))))
        return 0
    problems = check(root)
    for problem in problems:
        print(problem)
    if problems:
        print(f"{len(problems)} layer violation(s); the order is {' < '.join(LAYERS)} "
              "(docs/architecture.md)")
        return 1
    print(f"layers ok: {' < '.join(LAYERS)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
