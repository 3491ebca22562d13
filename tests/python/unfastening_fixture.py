"""Cycle files in the format of the unfastening data set (AAAipa/dataset_unfastening), made up
for the tests: the tool's JSON record with its metadata, an optional tightening step before the
loosening one, and a loosening graph sampled at equal angle steps of 5.3 deg (uneven times).

A detachable cycle breaks the screw loose (a torque peak of about -3 Nm within the first 40 deg
after the bit engages), then turns it out at a running torque of -0.08 Nm; a stripped one never
passes -0.15 Nm: the bit slips. That is what the real cycles show.

    python3 unfastening_fixture.py OUT.tar.xz [--cycles N]   (a smoke archive for the scripts)
"""
import argparse
import io
import json
import os
import tarfile

import numpy as np

ANGLE_STEP_DEG = 5.3
PROGRAM = "L_FixtureTorx_M5"  # metadata a model must never see


def cycle_record(number, detachable, rng, engage_deg=15.0, total_deg=1082.0, speed_dps=None,
                 tightening=False):
    """One cycle's JSON record."""
    speed = speed_dps if speed_dps else rng.choice([280.0, 500.0])
    angle = np.arange(0.0, total_deg, ANGLE_STEP_DEG)
    dt = ANGLE_STEP_DEG / speed * (1.0 + 0.05 * rng.standard_normal(angle.size))
    time = np.concatenate([[0.0], np.cumsum(np.abs(dt[1:]))])
    time[5] = time[4]  # the tool logs a sample twice now and then
    noise = 0.008 * rng.standard_normal(angle.size)
    after = np.clip(angle - engage_deg, 0.0, None)
    if detachable:
        peak = -3.0 * np.exp(-((after - 25.0) / 12.0) ** 2) * (after > 0)
        torque = np.where(after > 0, peak + np.where(after > 25.0, -0.08, 0.0), 0.0)
    else:
        torque = np.where(after > 0, -0.05 - 0.04 * np.sin(np.radians(after) * 6.0), 0.0)
    torque = np.round(torque + noise, 3)
    steps = []
    if tightening:
        steps.append({"name": "Verschrauben", "result": "OK",
                      "graph": {"time values": [0.0, 0.1], "angle values": [0.0, 10.0],
                                "torque values": [0.0, 1.0]}})
    steps.append({"name": "Lösen", "result": "OK" if detachable else "NOK", "speed": -40,
                  "graph": {"time values": [round(float(t), 4) for t in time],
                            "angle values": [round(float(a), 2) for a in angle],
                            "torque values": [float(x) for x in torque]}})
    return {"nr": 1, "result": "OK" if detachable else "NOK", "prg name": PROGRAM,
            "prg nr": 57, "cycle": number, "torque unit": "Nm", "total time": f"{time[-1]:.6f}",
            "tightening steps": steps}


def write_archive(path, cycles=3, splits=("dataset1",), seed=0):
    """A tar.xz like the data set's: SPLIT/{train,test}/{loesbar,nicht_loesbar}/Cycle_N.json,
    `cycles` per class and part. Returns {member name: record}."""
    rng = np.random.default_rng(seed)
    records, number = {}, 1000
    for split in splits:
        for part in ("train", "test"):
            for folder, detachable in (("loesbar", True), ("nicht_loesbar", False)):
                for i in range(cycles):
                    number += 1
                    records[f"{split}/{part}/{folder}/Cycle_{number}.json"] = cycle_record(
                        number, detachable, rng, engage_deg=10.0 + 5.0 * (i % 3),
                        tightening=i == 0)
    with tarfile.open(path, "w:xz") as archive:
        for name, record in records.items():
            data = json.dumps(record).encode()
            info = tarfile.TarInfo(name)
            info.size = len(data)
            archive.addfile(info, io.BytesIO(data))
    return records


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out")
    parser.add_argument("--cycles", type=int, default=3)
    parser.add_argument("--splits", default="dataset1")
    args = parser.parse_args()
    write_archive(args.out, args.cycles, tuple(args.splits.split(",")))
    print(os.path.abspath(args.out))
