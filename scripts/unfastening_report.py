#!/usr/bin/python3
"""The unfastening table: how early, in spindle angle, each estimator calls a stripped drive, as
the publication scores its own model (cycle accuracy within one revolution).

Usage:
  /usr/bin/python3 scripts/unfastening_report.py OUT [--splits dataset1,dataset2,...] \
      [--figure-split dataset1]

Reads, for each split S (default: every folder of OUT/runs, sorted) and each model folder M of
OUT/runs/S that holds test/online_steps.jsonl (cwt_cnn, seq_mlp, baseline first, in that order,
then any other, sorted): OUT/runs/S/M/test/online_steps.jsonl and eval.json (craft eval's, or
bench/unfastening_baseline.py's), and the test episodes OUT/data/S/test/<name> for the spindle
angle (qpos[:, 0]) and the step times.

Per cycle: engagement e = the first step with truth > 0 (none: the cycle is skipped and counted
as never engaged); a failure cycle has truth 2 somewhere; the first revolution ends at the first
step whose angle is 2 pi past the angle at e (none: the last step, counted as shorter than a
revolution), half a revolution likewise at pi; a failure is predicted at a step when the
confirmed state there is 2. Scored at the first revolution, half a revolution and the last step:
cycle accuracy, failure recall and failure precision (null with no predicted failure). Failure
latency, failure cycles only: angle and time from e to the first confirmed failure at or after
e (never: infinite, counted as missed); p50 and p90 by linear interpolation (an infinite
percentile is null in JSON, "missed" in the table). Per step: eval.json's confusion and accuracy.

Writes OUT/unfastening.json, OUT/unfastening.md (the table, printed too) and
OUT/unfastening_<figure split>.png (a detachable and a stripped test cycle of cwt_cnn, or of the
first model present: torque, RA scalogram, p(failure), confirmed z against the truth), each
atomically. Exit 1 on a missing or malformed input (naming it), 2 on a usage error.
"""
import argparse
import json
import math
import os
import sys

import h5py
import numpy as np

SCRIPT = "unfastening_report.py"
DATA_CREDIT = "AAAipa/dataset_unfastening (Fraunhofer IPA), CC BY 4.0"
PUBLISHED = {"cycle_accuracy": 0.98, "within": "one revolution",
             "source": "Al Assadi et al. 2022"}
MODEL_ORDER = ["cwt_cnn", "seq_mlp", "baseline"]
LABELS = ["no-contact", "success", "failure"]
FAILURE = 2
POINTS = {"first_revolution": 2 * math.pi, "half_revolution": math.pi, "end": None}
STEP_KEYS = ("name", "t_s", "truth", "states", "probabilities")
SCALOGRAM_WAVELET = "cmor1.5-1.0"
SCALOGRAM_FREQUENCIES = 24
SCALOGRAM_FALLBACK_HZ = (4.0, 24.0)


class Problem(Exception):
    """An input that is missing or not what it should be: "PATH: expected ..., found ..."."""


def atomic_target(path):
    """A hidden temporary name beside `path`: renamed into place only once complete."""
    folder = os.path.dirname(os.path.abspath(path))
    return os.path.join(folder, f".{os.path.basename(path)}.tmp-{os.getpid()}")


def write_atomic(path, text):
    """Writes text to a hidden temporary beside `path`, then renames it into place, so a reader
    never sees half a file."""
    temporary = atomic_target(path)
    try:
        with open(temporary, "w") as f:
            f.write(text)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def load_json(path, what):
    """A JSON file's content, or Problem naming the file."""
    if not os.path.isfile(path):
        raise Problem(f"{path}: expected {what}, found no such file")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as error:
        raise Problem(f"{path}: expected {what}, found unreadable JSON ({error})") from None


def load_steps(path):
    """online_steps.jsonl's episodes, each checked for the keys and lengths the report reads."""
    if not os.path.isfile(path):
        raise Problem(f"{path}: expected online_steps.jsonl (craft eval --test), found no such "
                      "file")
    episodes = []
    with open(path) as f:
        for number, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                episode = json.loads(line)
            except ValueError as error:
                raise Problem(f"{path}:{number}: expected a JSON object, found {error}") from None
            missing = [k for k in STEP_KEYS if k not in episode]
            if missing:
                raise Problem(f"{path}:{number}: expected keys {', '.join(STEP_KEYS)}, found no "
                              f"{', '.join(missing)}")
            lengths = {k: len(episode[k]) for k in STEP_KEYS[1:]}
            if len(set(lengths.values())) != 1:
                raise Problem(f"{path}:{number}: expected one t_s, truth, state and probability "
                              f"vector per step, found lengths {lengths}")
            episodes.append(episode)
    if not episodes:
        raise Problem(f"{path}: expected one episode per line, found none")
    return episodes


def load_eval(path):
    """eval.json's per-step labels, confusion and accuracy."""
    result = load_json(path, "eval.json (craft eval --test)")
    missing = [k for k in ("labels", "confusion", "accuracy")
               if not isinstance(result, dict) or k not in result]
    if missing:
        raise Problem(f"{path}: expected labels, confusion and accuracy, found no "
                      f"{', '.join(missing)}")
    return result


def read_episode(path, source, torque=False):
    """(t, spindle angle) of a test episode, with (tactile_t, torque) when `torque`."""
    if not os.path.isfile(path):
        raise Problem(f"{path}: expected the test episode that {source} names, found no such "
                      "file")
    try:
        with h5py.File(path, "r") as f:
            t = np.asarray(f["observations/t"], dtype=np.float64)
            qpos = np.asarray(f["observations/qpos"], dtype=np.float64)
            extra = ((np.asarray(f["observations/tactile_t"], dtype=np.float64),
                      np.asarray(f["observations/tactile"], dtype=np.float64).reshape(-1))
                     if torque else ())
    except KeyError as error:
        raise Problem(f"{path}: expected observations/t, qpos (and for the figure tactile, "
                      f"tactile_t), found {error}") from None
    except OSError as error:
        raise Problem(f"{path}: expected an HDF5 episode, found {error}") from None
    if qpos.ndim != 2 or qpos.shape[0] != t.shape[0] or qpos.shape[1] < 1:
        raise Problem(f"{path}: observations/qpos: expected [T, 1] spindle angles for the "
                      f"{t.shape[0]} steps, found shape {list(qpos.shape)}")
    return (t, qpos[:, 0], *extra)


def first_at_least(values, threshold, start):
    """The first index >= start with values >= threshold, or None."""
    hits = np.nonzero(values[start:] >= threshold)[0]
    return int(start + hits[0]) if hits.size else None


def cycle_points(truth, angle):
    """Engagement and the steps the cycle is scored at, or None for a cycle never engaged.
    "short" says the angle never turned a full revolution past engagement."""
    engaged = np.nonzero(truth > 0)[0]
    if not engaged.size:
        return None
    e, last = int(engaged[0]), len(truth) - 1
    points = {"engagement": e, "short": False}
    for point, turn in POINTS.items():
        k = last if turn is None else first_at_least(angle, angle[e] + turn, e)
        if k is None:
            k, points["short"] = last, points["short"] or point == "first_revolution"
        points[point] = k
    return points


def ratio(numerator, denominator):
    """numerator / denominator, or None (JSON null) when nothing was counted."""
    return numerator / denominator if denominator else None


def cycle_scores(predicted, actual):
    """Cycle accuracy, failure recall and precision of per-cycle failure calls."""
    predicted, actual = np.asarray(predicted, bool), np.asarray(actual, bool)
    hits = int((predicted & actual).sum())
    return {"cycle_accuracy": ratio(int((predicted == actual).sum()), predicted.size),
            "failure_recall": ratio(hits, int(actual.sum())),
            "failure_precision": ratio(hits, int(predicted.sum()))}


def percentile_linear(values, q):
    """numpy's linear percentile, but exact with infinite values, where numpy gives nan
    (inf * 0): infinite when the interpolation gives an infinite value weight, None for no
    values."""
    v = np.sort(np.asarray(values, dtype=np.float64))
    if not v.size:
        return None
    if np.isfinite(v).all():
        return float(np.percentile(v, q))
    h = (v.size - 1) * q / 100.0
    lo, hi = int(math.floor(h)), int(math.ceil(h))
    if math.isinf(v[hi]):
        return math.inf
    return float(v[lo] + (v[hi] - v[lo]) * (h - lo))


def finite(value):
    """A JSON-safe number: None for an infinite (or missing) value."""
    return None if value is None or math.isinf(value) else value


def latency(states, points, angle, t):
    """(degrees, seconds) from engagement to the first confirmed failure, inf when never."""
    e = points["engagement"]
    hits = np.nonzero(states[e:] == FAILURE)[0]
    if not hits.size:
        return math.inf, math.inf
    k = e + int(hits[0])
    return math.degrees(angle[k] - angle[e]), float(t[k] - t[e])


def score_model(out, split, model, episode_cache):
    """The unfastening.json entry of one split and model, and its cycles for the figure."""
    folder = os.path.join(out, "runs", split, model, "test")
    steps_path = os.path.join(folder, "online_steps.jsonl")
    evaluation = load_eval(os.path.join(folder, "eval.json"))
    predicted = {point: [] for point in POINTS}
    failures, lat_deg, lat_s, cycles = [], [], [], []
    never, short = 0, 0
    for record in load_steps(steps_path):
        path = os.path.join(out, "data", split, "test", record["name"])
        if path not in episode_cache:
            episode_cache[path] = read_episode(path, steps_path)
        t, angle = episode_cache[path][:2]
        truth, states = np.asarray(record["truth"]), np.asarray(record["states"])
        if truth.size != t.size:
            raise Problem(f"{steps_path}: {record['name']}: expected {t.size} steps as in "
                          f"{path}, found {truth.size}")
        points = cycle_points(truth, angle)
        if points is None:
            never += 1
            continue
        short += points["short"]
        failed = bool((truth == FAILURE).any())
        failures.append(failed)
        for point in POINTS:
            predicted[point].append(bool(states[points[point]] == FAILURE))
        if failed:
            degrees, seconds = latency(states, points, angle, t)
            lat_deg.append(degrees)
            lat_s.append(seconds)
        cycles.append({"record": record, "path": path, "failed": failed, "points": points})
    result = {"cycles": len(failures), "failure_cycles": int(sum(failures)),
              "never_engaged": never, "shorter_than_a_revolution": int(short)}
    for point in POINTS:
        result[point] = cycle_scores(predicted[point], failures)
    for key, values in (("latency_deg", lat_deg), ("latency_s", lat_s)):
        result[key] = {f"p{q}": finite(percentile_linear(values, q)) for q in (50, 90)}
    result["missed"] = int(sum(math.isinf(v) for v in lat_deg))
    result["step_accuracy"] = evaluation["accuracy"]
    result["step_confusion"] = {"labels": evaluation["labels"],
                                "counts": evaluation["confusion"]}
    # The text table tells a missed percentile from one without failure cycles.
    text = {key: {f"p{q}": percentile_linear(values, q) for q in (50, 90)}
            for key, values in (("deg", lat_deg), ("s", lat_s))}
    return result, cycles, text


def split_names(out, requested):
    """The splits to report: --splits in its order, else every folder of OUT/runs, sorted."""
    runs = os.path.join(out, "runs")
    if not os.path.isdir(runs):
        raise Problem(f"{runs}: expected a folder of split run folders (runs/S/M/test), found "
                      "no such folder")
    if requested:
        names = [s for s in requested.split(",") if s]
        for name in names:
            if not os.path.isdir(os.path.join(runs, name)):
                raise Problem(f"{os.path.join(runs, name)}: expected the run folders of split "
                              f"{name}, found no such folder")
        return names
    names = sorted(n for n in os.listdir(runs)
                   if os.path.isdir(os.path.join(runs, n)) and not n.startswith("."))
    if not names:
        raise Problem(f"{runs}: expected split folders, found none")
    return names


def model_names(out, split):
    """The split's model folders with test/online_steps.jsonl: the expected ones in
    MODEL_ORDER, then any other, sorted."""
    folder = os.path.join(out, "runs", split)
    found = [n for n in os.listdir(folder)
             if os.path.isfile(os.path.join(folder, n, "test", "online_steps.jsonl"))]
    ordered = [m for m in MODEL_ORDER if m in found] + sorted(set(found) - set(MODEL_ORDER))
    if not ordered:
        raise Problem(f"{folder}: expected model folders with test/online_steps.jsonl, found "
                      "none")
    return ordered


def number(value):
    """0.984, or a dash for a score that counted nothing."""
    return "–" if value is None else f"{value:.3f}"


def latency_text(degrees, seconds):
    """228° (0.48 s), "missed" for an infinite percentile, a dash for no failure cycle."""
    if degrees is None:
        return "–"
    if math.isinf(degrees):
        return "missed"
    return f"{degrees:.0f}° ({seconds:.2f} s)"


HEADER = ["split", "model", "test cycles (failures)", "accuracy @ 1 rev", "recall @ 1 rev",
          "precision @ 1 rev", "accuracy @ ½ rev", "accuracy @ end",
          "failure latency p50 / p90", "per-step accuracy"]


def markdown(splits, texts):
    """The table, one row per split and model, the notes on skipped and short cycles, and the
    published figure."""
    rows = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    notes = []
    for split, models in splits.items():
        for model, r in models.items():
            lat = texts[split][model]
            first = r["first_revolution"]
            rows.append("| " + " | ".join([
                split, model, f"{r['cycles']} ({r['failure_cycles']})",
                number(first["cycle_accuracy"]), number(first["failure_recall"]),
                number(first["failure_precision"]),
                number(r["half_revolution"]["cycle_accuracy"]),
                number(r["end"]["cycle_accuracy"]),
                latency_text(lat["deg"]["p50"], lat["s"]["p50"]) + " / " +
                latency_text(lat["deg"]["p90"], lat["s"]["p90"]),
                number(r["step_accuracy"])]) + " |")
            counts = [text for key, text in (
                ("never_engaged", f"{r['never_engaged']} test cycles never engaged (not scored)"),
                ("shorter_than_a_revolution", f"{r['shorter_than_a_revolution']} shorter than "
                 "a revolution (scored at their last step)"),
                ("missed", f"{r['missed']} of {r['failure_cycles']} failure cycles never called "
                 "failure")) if r[key]]
            if counts:
                notes.append(f"- {split} {model}: " + "; ".join(counts))
    published = (f"Published: cycle accuracy {PUBLISHED['cycle_accuracy']:.2f} within "
                 f"{PUBLISHED['within']} ({PUBLISHED['source']}). Data: {DATA_CREDIT}.")
    return "\n".join(rows + ([""] + notes if notes else []) + ["", published]) + "\n"


def median_cycle(cycles, failed):
    """The cycle of the class with the median number of steps (ties by name; the lower middle
    of an even count), or None."""
    chosen = sorted((c for c in cycles if c["failed"] == failed),
                    key=lambda c: (len(c["record"]["t_s"]), c["record"]["name"]))
    return chosen[(len(chosen) - 1) // 2] if chosen else None


def scalogram_band(out, split, model):
    """(low, high) Hz of the RA bands, from the run's config.json (ra1_low_hz, ra2_high_hz);
    4 and 24 Hz when there is none (the baseline's folder)."""
    path = os.path.join(out, "runs", split, model, "config.json")
    if not os.path.isfile(path):
        return SCALOGRAM_FALLBACK_HZ
    config = load_json(path, "a run config")
    signals = (config.get("signals") if isinstance(config, dict) else None) or {}
    try:
        return float(signals["ra1_low_hz"]), float(signals["ra2_high_hz"])
    except (KeyError, TypeError, ValueError):
        return SCALOGRAM_FALLBACK_HZ


def scalogram(tactile_t, torque, band):
    """(grid times, frequencies, |CWT|) of the torque resampled linearly to a uniform grid at
    the cycle's median rate: the uneven samples of an angle-triggered tool need one rate. The
    cycle's mean is taken off first, so that the zero padding at the ends does not turn a
    torque level of several Nm into edge energy that swamps the band."""
    import pywt
    rate = 1.0 / float(np.median(np.diff(tactile_t)))
    n = int(math.floor((tactile_t[-1] - tactile_t[0]) * rate)) + 1
    grid = tactile_t[0] + np.arange(n) / rate
    x = np.interp(grid, tactile_t, torque)
    x = x - x.mean()
    low, high = band[0], min(band[1], 0.95 * rate / 2)
    freqs = np.geomspace(low, max(high, low * 1.01), SCALOGRAM_FREQUENCIES)
    scales = pywt.central_frequency(SCALOGRAM_WAVELET) * rate / freqs
    coefs, _ = pywt.cwt(x, scales, SCALOGRAM_WAVELET, sampling_period=1.0 / rate)
    return grid, freqs, np.abs(coefs)


def draw_cycle(axes, cycle, episode, band):
    """One column of the figure: torque, RA scalogram, p(failure), confirmed z vs truth."""
    record, points = cycle["record"], cycle["points"]
    t, _, tactile_t, torque = episode
    t_e, t_rev = t[points["engagement"]], t[points["first_revolution"]]
    ax = axes[0]
    ax.plot(tactile_t, torque, lw=0.8, color="k")
    ax.axvline(t_e, color="tab:green", ls="--", lw=1, label="engagement")
    ax.set_ylabel("torque (Nm)")
    ax.legend(loc="upper right", fontsize=7)
    grid, freqs, magnitude = scalogram(tactile_t, torque, band)
    ax = axes[1]
    ax.imshow(magnitude, aspect="auto", origin="lower", cmap="magma", interpolation="nearest",
              extent=(grid[0], grid[-1], -0.5, len(freqs) - 0.5))
    ticks = np.linspace(0, len(freqs) - 1, 4).round().astype(int)
    ax.set_yticks(ticks)
    ax.set_yticklabels([f"{freqs[i]:.1f}" for i in ticks])
    ax.set_ylabel("RA |CWT|\nfrequency (Hz)")
    ax = axes[2]
    ax.plot(record["t_s"], np.asarray(record["probabilities"], dtype=np.float64)[:, FAILURE],
            color="tab:red", lw=1)
    ax.axvline(t_e, color="tab:green", ls="--", lw=1)
    ax.set_ylim(-0.03, 1.03)
    ax.set_ylabel("p(failure)")
    ax = axes[3]
    ax.step(record["t_s"], record["truth"], where="post", color="0.6", lw=2, label="truth")
    ax.step(record["t_s"], record["states"], where="post", color="tab:blue", lw=1,
            label="confirmed z")
    ax.axvline(t_rev, color="tab:purple", ls=":", lw=1.2, label="first revolution")
    ax.set_yticks(range(len(LABELS)))
    ax.set_yticklabels(LABELS)
    ax.set_ylim(-0.3, 2.3)
    ax.set_xlabel("time (s)")
    ax.legend(loc="center right", fontsize=7)


def figure(path, split, model, cycles, episode_cache, band):
    """Two columns (a detachable and a stripped test cycle, each its class's median length),
    four rows; written atomically at dpi 110. Returns the cycle names shown."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(4, 2, figsize=(12, 10), sharex="col")
    shown = {}
    for column, (failed, kind) in enumerate(((False, "detachable"), (True, "stripped"))):
        cycle = median_cycle(cycles, failed)
        column_axes = axes[:, column]
        if cycle is None:
            for ax in column_axes:
                ax.axis("off")
            column_axes[0].set_title(f"no {kind} test cycle")
            continue
        name = cycle["record"]["name"]
        shown["failure" if failed else "success"] = name
        episode = read_episode(cycle["path"], "online_steps.jsonl", torque=True)
        draw_cycle(column_axes, cycle, episode, band)
        column_axes[0].set_title(f"{os.path.splitext(name)[0]}: {kind} "
                                 f"({'failure' if failed else 'success'})")
    fig.suptitle(f"{split} test cycles, {model}: "
                 + ", ".join(os.path.splitext(n)[0] for n in shown.values())
                 + f"\nData: {DATA_CREDIT}", fontsize=10)
    fig.tight_layout()
    temporary = atomic_target(path)
    try:
        fig.savefig(temporary, dpi=110, format="png")
        os.replace(temporary, path)
    finally:
        plt.close(fig)
        if os.path.exists(temporary):
            os.remove(temporary)
    return shown


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog=SCRIPT, description=__doc__.split("\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="the folder with data/S/test and runs/S/M/test")
    parser.add_argument("--splits", default="",
                        help="comma-separated splits (default: every folder of OUT/runs)")
    parser.add_argument("--figure-split", default="",
                        help="the split whose cycles the figure shows (default: the first)")
    return parser.parse_args(argv)


def run(args):
    """Scores every split and model, then writes the JSON, the table and the figure."""
    out = args.out
    splits = split_names(out, args.splits)
    figure_split = args.figure_split or splits[0]
    if figure_split not in splits:
        raise Problem(f"{os.path.join(out, 'runs', figure_split)}: expected the figure's split "
                      f"among {', '.join(splits)}, found it not reported")
    results, texts, figure_cycles = {}, {}, None
    for split in splits:
        cache = {}
        results[split], texts[split] = {}, {}
        models = model_names(out, split)
        figure_model = "cwt_cnn" if "cwt_cnn" in models else models[0]
        for model in models:
            results[split][model], cycles, texts[split][model] = score_model(
                out, split, model, cache)
            if split == figure_split and model == figure_model:
                figure_cycles = (figure_model, cycles, cache)
    report = {"data": DATA_CREDIT, "published": PUBLISHED, "splits": results}
    table = markdown(results, texts)
    figure_path = os.path.join(out, f"unfastening_{figure_split}.png")
    model, cycles, cache = figure_cycles
    shown = figure(figure_path, figure_split, model, cycles, cache,
                   scalogram_band(out, figure_split, model))
    report["figure"] = {"path": os.path.basename(figure_path), "split": figure_split,
                        "model": model, **shown}
    json_path, md_path = os.path.join(out, "unfastening.json"), os.path.join(out, "unfastening.md")
    write_atomic(json_path, json.dumps(report, indent=2, allow_nan=False) + "\n")
    write_atomic(md_path, table)
    print(table, end="")
    for path in (json_path, md_path, figure_path):
        print(f"wrote {path}")


def main(argv=None):
    args = parse_args(argv)
    try:
        run(args)
    except Problem as error:
        print(f"{SCRIPT}: {error}", file=sys.stderr)
        return 1
    except OSError as error:
        print(f"{SCRIPT}: {error.filename or args.out}: expected a readable input and a writable "
              f"output, found {error.strerror or error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
