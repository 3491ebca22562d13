#!/usr/bin/env python3
"""CRAFT's layer check (docs/architecture.md): every #include "..." between modules goes down the
layer order, and names a module the including one declares in its CMakeLists.txt DEPENDS.

Usage: check_layers.py [REPO_ROOT]. Prints one line per violation, "file:line: ...", and exits 1
when there is any; 0 otherwise. Standard library only.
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
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                           os.path.join(os.path.dirname(__file__), "..", ".."))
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
