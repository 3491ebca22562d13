#!/usr/bin/env python3
"""Convert the unfastening cycles of a cordless nutrunner (JSON) into CRAFT episodes.

    python3 examples/unfastening/convert.py unfastening_json.tar.xz --out DATA [--splits dataset1]

The data set (Fraunhofer IPA, AAAipa/dataset_unfastening, CC BY 4.0) holds one JSON file per
unfastening cycle, in published splits: datasetN/{train,test}/{loesbar,nicht_loesbar}/*.json
(detachable: the screw came out; not detachable: a stripped drive). Each split's parts become
DATA/datasetN/train and DATA/datasetN/test, as the publication split them: one episode per
cycle and an outcomes.csv (episode file, outcome) beside them. The per-step labels are then made
from the outcomes by `craft label` (not here):

    craft label DATA/dataset1/train --outcomes DATA/dataset1/train/outcomes.csv

What an episode holds, from the cycle's last tightening step (the loosening):
- the tool's torque (Nm) as a 1 x 1 tactile stream with its own timestamps. The tool samples at
  equal angle steps (about 5.3 deg), so the times are uneven and the rate is each cycle's own
  (about 53 Hz at the slow program speed, 90-100 Hz at the fast one);
- the spindle angle (rad) as the robot's one joint, "spindle": qpos at control steps of
  --control-rate-hz (default 50 Hz: the estimator's decision rate, about one torque sample per
  step), interpolated from the tool's angle record; the command is the next step's angle.
Nothing else of the tool's record goes into the episode: the program name, the tool's own
result and its speed setting would tell a model the answer without the torque.

Each episode is written by examples/python/write_episodes.py's writer (a temporary file, then a
rename), so a failed conversion leaves no partial episode. Exit 1 on a file that cannot be read.
"""
import argparse
import csv
import json
import os
import sys
import tarfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import write_episodes  # noqa: E402  (examples/python/write_episodes.py)

OUTCOMES = {"loesbar": "success", "nicht_loesbar": "failure"}
OUTCOMES_FILE = "outcomes.csv"


def cycle_files(source):
    """(split, part, outcome, name, read) for every cycle file of `source`, an archive or the
    folder it unpacks to; read() returns the file's bytes."""
    def parse(relative):
        parts = relative.replace(os.sep, "/").split("/")
        if len(parts) != 4 or not parts[3].endswith(".json") or parts[2] not in OUTCOMES:
            return None
        return parts[0], parts[1], OUTCOMES[parts[2]], parts[3][:-len(".json")]

    if os.path.isdir(source):
        for root, _, files in sorted(os.walk(source)):
            for file in sorted(files):
                path = os.path.join(root, file)
                found = parse(os.path.relpath(path, source))
                if found:
                    yield (*found, lambda p=path: open(p, "rb").read())
        return
    with tarfile.open(source) as archive:
        for member in archive:
            found = parse(member.name) if member.isfile() else None
            if found:
                data = archive.extractfile(member).read()
                yield (*found, lambda d=data: d)


def cycle_arrays(record, name, control_rate_hz):
    """The episode's arrays from one cycle's JSON record (ValueError naming the field)."""
    try:
        graph = record["tightening steps"][-1]["graph"]
        t = np.asarray(graph["time values"], dtype=np.float64)
        angle_deg = np.asarray(graph["angle values"], dtype=np.float64)
        torque = np.asarray(graph["torque values"], dtype=np.float64)
    except (KeyError, IndexError, TypeError) as error:
        raise ValueError(f"{name}: tightening steps[-1].graph: expected time, angle and torque "
                         f"values, found none ({error})") from None
    if not (t.shape == angle_deg.shape == torque.shape) or t.size < 4:
        raise ValueError(f"{name}: graph: expected equal-length value lists of 4 or more, found "
                         f"{t.size} times, {angle_deg.size} angles, {torque.size} torques")
    # A repeated timestamp (the tool logged one sample twice) is kept once: times must increase.
    keep = np.concatenate([[True], np.diff(t) > 0])
    t, angle_deg, torque = t[keep], angle_deg[keep], torque[keep]
    steps = int(np.floor((t[-1] - t[0]) * control_rate_hz)) + 1
    step_t = t[0] + np.arange(steps) / control_rate_hz
    qpos = np.radians(np.interp(step_t, t, angle_deg))[:, None]
    action = np.concatenate([qpos[1:], qpos[-1:]])  # the spindle's next angle
    return {
        "tactile": torque.astype(np.float32)[:, None, None],
        "tactile_t": t,
        "t": step_t,
        "qpos": qpos.astype(np.float32),
        "qvel": np.gradient(qpos[:, 0], step_t)[:, None].astype(np.float32),
        "action": action.astype(np.float32),
        "names": np.array(["nutrunner"]),
        "joint_names": np.array(["spindle"]),
        "action_names": np.array(["spindle"]),
    }


def write_outcomes(folder, outcomes):
    """outcomes.csv of `folder`, atomically: episode file, outcome."""
    temporary = os.path.join(folder, f".{OUTCOMES_FILE}.tmp-{os.getpid()}")
    with open(temporary, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["episode", "outcome"])
        writer.writerows(sorted(outcomes.items()))
    os.replace(temporary, os.path.join(folder, OUTCOMES_FILE))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("source", help="unfastening_json.tar.xz, or the folder it unpacks to")
    parser.add_argument("--out", required=True, help="folder for datasetN/{train,test}")
    parser.add_argument("--splits", default="",
                        help="comma-separated splits to convert (default: all)")
    parser.add_argument("--control-rate-hz", type=float, default=50.0,
                        help="control steps per second (the estimator's decision rate)")
    parser.add_argument("--limit", type=int, default=0,
                        help="at most this many cycles per split part and outcome (0 = all)")
    args = parser.parse_args(argv)
    wanted = {s for s in args.splits.split(",") if s}
    outcomes, counts = {}, {}
    try:
        for split, part, outcome, name, read in cycle_files(args.source):
            if wanted and split not in wanted:
                continue
            key = (split, part, outcome)
            if args.limit and counts.get(key, 0) >= args.limit:
                continue
            counts[key] = counts.get(key, 0) + 1
            folder = os.path.join(args.out, split, part)
            os.makedirs(folder, exist_ok=True)
            where = f"{args.source}: {split}/{part}/{name}.json"
            try:
                arrays = cycle_arrays(json.loads(read()), where, args.control_rate_hz)
            except json.JSONDecodeError as error:
                raise ValueError(f"{where}: expected JSON, found {error}") from None
            file = f"{name}.hdf5"
            rate = write_episodes.mean_rate_hz(arrays["tactile_t"], f"{where}: time values")
            write_episodes.write_episode(os.path.join(folder, file), arrays, rate,
                                         args.control_rate_hz, f"unfasten {name}")
            outcomes.setdefault(folder, {})[file] = outcome
    except (OSError, ValueError, tarfile.TarError) as error:
        print(f"convert.py: error: {error}", file=sys.stderr)
        return 1
    if not outcomes:
        print(f"convert.py: error: {args.source}: expected datasetN/{{train,test}}/"
              f"{{loesbar,nicht_loesbar}}/*.json{' of ' + args.splits if wanted else ''}, "
              "found none", file=sys.stderr)
        return 1
    for folder, by_file in sorted(outcomes.items()):
        write_outcomes(folder, by_file)
        failures = sum(1 for o in by_file.values() if o == "failure")
        print(f"{folder}: {len(by_file)} episodes ({len(by_file) - failures} success, "
              f"{failures} failure), {OUTCOMES_FILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
