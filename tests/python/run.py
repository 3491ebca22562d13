"""Runs pytest on the given test files with its temporary folders in one scratch folder that is
removed afterwards: ctest's scratch TMPDIR must be left empty (scripts/test.sh checks it)."""
import sys
import tempfile

import pytest

with tempfile.TemporaryDirectory(prefix="craft-pytest-") as scratch:
    code = pytest.main(["-q", "-p", "no:cacheprovider", "--basetemp", scratch, *sys.argv[1:]])
sys.exit(int(code))
