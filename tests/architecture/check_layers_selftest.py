#!/usr/bin/env python3
"""The layer check against tiny trees made here: it must pass a clean tree and name the file and
line of an upward include, a cycle, an undeclared module, a DEPENDS that points up, a
namespace that is not its folder's, a file too long, and an architecture doc whose layers are
not the ones drawn from the code."""
import os
import subprocess
import sys
import tempfile
import unittest

CHECK = os.path.join(os.path.dirname(os.path.abspath(__file__)), "check_layers.py")


def make_tree(root, files):
    for path, text in files.items():
        full = os.path.join(root, path)
        os.makedirs(os.path.dirname(full), exist_ok=True)
        with open(full, "w", encoding="utf-8") as handle:
            handle.write(text)


CLEAN = {
    "src/core/CMakeLists.txt": "craft_module(core)\n",
    "src/core/error.h": "#pragma once\n",
    "src/signals/CMakeLists.txt": "craft_module(signals DEPENDS core domain)\n",
    "src/signals/cwt.h": '#pragma once\n#include "core/error.h"\n',
    "src/domain/CMakeLists.txt": "craft_module(domain DEPENDS core)\n",
    "src/domain/episode.h": '#pragma once\n#include "core/error.h"\n',
    "apps/main.cpp": '#include "signals/cwt.h"\n',
}


class LayerCheck(unittest.TestCase):
    def run_check(self, files):
        with tempfile.TemporaryDirectory() as root:
            make_tree(root, files)
            done = subprocess.run([sys.executable, CHECK, root], capture_output=True, text=True)
            return done.returncode, done.stdout

    def test_a_clean_tree_passes(self):
        code, out = self.run_check(CLEAN)
        self.assertEqual(code, 0, out)

    def assert_refused(self, edits, present, absent=()):
        """CLEAN with `edits` applied fails the check, its output naming each of `present` and
        none of `absent`."""
        code, out = self.run_check({**CLEAN, **edits})
        self.assertEqual(code, 1, out)
        for text in present:
            self.assertIn(text, out)
        for text in absent:
            self.assertNotIn(text, out)

    def test_an_upward_include_names_the_file_and_line(self):
        self.assert_refused(
            {"src/core/error.h": '#pragma once\n\n#include "signals/cwt.h"\n'},
            ["src/core/error.h:3: includes \"signals/cwt.h\"", "a layer above it"],
        )

    def test_a_cycle_is_caught_on_its_upward_side(self):
        self.assert_refused(
            {
                "src/domain/episode.h": '#pragma once\n#include "signals/cwt.h"\n',
                "src/signals/cwt.h": '#pragma once\n#include "domain/episode.h"\n',
            },
            ["src/domain/episode.h:2"],
            absent=["src/signals/cwt.h:2"],
        )

    def test_an_undeclared_module_is_named(self):
        self.assert_refused(
            {"src/domain/CMakeLists.txt": "craft_module(domain)\n"},
            ["src/domain/episode.h:2", "does not list in DEPENDS"],
        )

    def test_depends_that_points_up_is_named(self):
        self.assert_refused(
            {"src/core/CMakeLists.txt": "craft_module(core DEPENDS signals)\n"},
            ["src/core/CMakeLists.txt: DEPENDS names 'signals'"],
        )

    def test_no_module_includes_a_consumer(self):
        self.assert_refused(
            {
                "apps/cli.h": "#pragma once\n",
                "src/signals/cwt.h": '#pragma once\n#include "apps/cli.h"\n',
            },
            ["src/signals/cwt.h:2"],
        )

    def test_export_cannot_include_the_simulator(self):
        self.assert_refused(
            {
                "src/sim/CMakeLists.txt": "craft_module(sim DEPENDS core)\n",
                "src/sim/unscrew_sim.h": "#pragma once\n",
                "src/export/CMakeLists.txt": "craft_module(export DEPENDS core sim)\n",
                "src/export/export.cpp": '#include "sim/unscrew_sim.h"\n',
            },
            ["src/export/CMakeLists.txt: DEPENDS names 'sim', a layer at or above 'export'",
             "src/export/export.cpp:1", "a layer above it"],
        )

    def test_the_robot_agnostic_folders_never_name_the_simulator(self):
        self.assert_refused(
            {"src/runtime/runtime.cpp": "// holds the ALOHA order\nauto n = sim::names();\n",
             "include/craft/runtime.h": "// joints in the simulator's order\n"},
            ["src/runtime/runtime.cpp:2: names the simulator",
             "include/craft/runtime.h:1: names the simulator"],
            absent=["src/runtime/runtime.cpp:1"],
        )

    def test_a_namespace_that_is_not_its_folders_is_named(self):
        self.assert_refused(
            {"src/signals/cwt.h": "#pragma once\nnamespace craft::viz {\nint f();\n}\n",
             "src/domain/episode.h": "namespace craft {\nstruct Episode;\n}\n",
             "src/core/error.h": "namespace craft::signals {\nint g();\n}\n"},
            ["src/signals/cwt.h:2: namespace craft::viz in module 'signals', expected "
             "craft::signals",
             "src/core/error.h:1: namespace craft::signals in module 'core', expected craft "],
            absent=["src/domain/episode.h"],
        )

    def test_forward_declarations_of_a_lower_modules_types_pass(self):
        code, out = self.run_check({
            **CLEAN,
            "src/signals/cwt.h": "namespace craft {\nclass WorkerThread;\n}\n\n"
                                 "namespace craft::signals {\nint f();\n}\n"})
        self.assertEqual(code, 0, out)

    def test_a_file_over_800_lines_is_named(self):
        self.assert_refused(
            {"src/signals/cwt.h": "#pragma once\n" + "int x;\n" * 800},
            ["src/signals/cwt.h:1: 801 lines, expected at most 800"],
            absent=["src/core/error.h"],
        )

    def test_the_documented_layers_are_the_ones_drawn_from_the_code(self):
        with tempfile.TemporaryDirectory() as root:
            make_tree(root, CLEAN)
            drawn = subprocess.run([sys.executable, CHECK, "--draw", root], capture_output=True,
                                   text=True, check=True).stdout
        self.assertIn("  core --> domain\n  domain --> signals\n", drawn)
        self.assertNotIn("core --> signals", drawn)  # domain already brings it
        self.assertIn("| 5 | signals | `src/signals` | core, domain |", drawn)
        doc = "# Architecture\n\n" + drawn
        code, out = self.run_check({**CLEAN, "docs/architecture.md": doc})
        self.assertEqual(code, 0, out)
        self.assert_refused(
            {"docs/architecture.md": doc.replace("| core, domain |", "| core |")},
            ["docs/architecture.md:", "expected the layers drawn from the code, "
             "\"| 5 | signals | `src/signals` | core, domain |\""],
        )


if __name__ == "__main__":
    unittest.main()
