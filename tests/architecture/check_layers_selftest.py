#!/usr/bin/env python3
"""The layer check against tiny trees made here: it must pass a clean tree and name the file and
line of an upward include, a cycle, an undeclared module and a DEPENDS that points up."""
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

    def test_an_upward_include_names_the_file_and_line(self):
        files = dict(CLEAN)
        files["src/core/error.h"] = '#pragma once\n\n#include "signals/cwt.h"\n'
        code, out = self.run_check(files)
        self.assertEqual(code, 1)
        self.assertIn("src/core/error.h:3: includes \"signals/cwt.h\"", out)
        self.assertIn("a layer above it", out)

    def test_a_cycle_is_caught_on_its_upward_side(self):
        files = dict(CLEAN)
        files["src/domain/episode.h"] = '#pragma once\n#include "signals/cwt.h"\n'
        files["src/signals/cwt.h"] = '#pragma once\n#include "domain/episode.h"\n'
        code, out = self.run_check(files)
        self.assertEqual(code, 1)
        self.assertIn("src/domain/episode.h:2", out)
        self.assertNotIn("src/signals/cwt.h:2", out)

    def test_an_undeclared_module_is_named(self):
        files = dict(CLEAN)
        files["src/domain/CMakeLists.txt"] = "craft_module(domain)\n"
        code, out = self.run_check(files)
        self.assertEqual(code, 1)
        self.assertIn("src/domain/episode.h:2", out)
        self.assertIn("does not list in DEPENDS", out)

    def test_depends_that_points_up_is_named(self):
        files = dict(CLEAN)
        files["src/core/CMakeLists.txt"] = "craft_module(core DEPENDS signals)\n"
        code, out = self.run_check(files)
        self.assertEqual(code, 1)
        self.assertIn("src/core/CMakeLists.txt: DEPENDS names 'signals'", out)

    def test_no_module_includes_a_consumer(self):
        files = dict(CLEAN)
        files["apps/cli.h"] = "#pragma once\n"
        files["src/signals/cwt.h"] = '#pragma once\n#include "apps/cli.h"\n'
        code, out = self.run_check(files)
        self.assertEqual(code, 1)
        self.assertIn("src/signals/cwt.h:2", out)


if __name__ == "__main__":
    unittest.main()
