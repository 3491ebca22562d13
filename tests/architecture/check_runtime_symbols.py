#!/usr/bin/env python3
"""craft_runtime holds nothing for training, export, datasets or HDF5 (docs/architecture.md).

Usage: check_runtime_symbols.py LIB.a [LIB.a ...]: the robot library and the CRAFT libraries it
links. Every symbol they define or reference is read with `nm -C`; one that belongs to training
(torch::optim), HDF5 (H5*), the datasets, train, export or sim modules is printed with its
library, and the exit code is 1. Standard library only.
"""
import re
import subprocess
import sys

FORBIDDEN = [
    ("torch::optim (training)", re.compile(r"torch::optim::")),
    ("HDF5", re.compile(r"(^|[^\w])H5[A-Z]\w*")),
    ("the datasets module", re.compile(r"craft::(read_episode|write_episode|inspect_episode|"
                                       r"list_episode_files|hdf5::|build_estimator_samples|"
                                       r"scan_estimator_episodes)")),
    ("the train module", re.compile(r"craft::(run_training|TrainTask|MetricsLog|"
                                    r"prepare_run_folder)")),
    ("the export module", re.compile(r"craft::runtime::export_")),
    ("the simulator", re.compile(r"craft::sim::")),
]


def main():
    if len(sys.argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    found = 0
    for library in sys.argv[1:]:
        try:
            listing = subprocess.run(["nm", "-C", library], capture_output=True, text=True,
                                     check=True).stdout
        except (OSError, subprocess.CalledProcessError) as error:
            print(f"{library}: expected a static library nm can read, found an error ({error})")
            return 1
        for line in listing.splitlines():
            symbol = line[19:] if len(line) > 19 else line
            for what, pattern in FORBIDDEN:
                if pattern.search(symbol):
                    found += 1
                    if found <= 40:
                        print(f"{library}: {what}: {line.strip()}")
    if found:
        print(f"{found} symbol(s) of training, export, datasets or HDF5 in the robot library")
        return 1
    print(f"runtime symbols ok: {len(sys.argv) - 1} libraries, no training, export, datasets, "
          "simulator or HDF5 symbol")
    return 0


if __name__ == "__main__":
    sys.exit(main())
