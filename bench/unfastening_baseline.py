#!/usr/bin/python3
"""A simple baseline for the unfastening table: multinomial logistic regression on statistics of
the same torque history the CRAFT estimator sees, so the table shows what the wavelet
scalograms add over a handful of numbers.

Usage:
  /usr/bin/python3 bench/unfastening_baseline.py --train DIR --test DIR --config CONFIG.json \
      --out DIR [--split SPLIT.json]

CONFIG.json is an estimator run's config.json (or a shipped estimator config): its "signals"
give the history, history_s = frame_length_s + (num_frames - 1) * hop_s (hop = frame_length_s
when frame_hop_s is 0); its "online" the filter (ema_alpha, duration_ms); its "data" the stride
of the scored steps (val_stride_s), as `craft eval --test` scores them.

At control step k (time t_k) the window is the torque samples with
t_k - history_s < tactile_t <= t_k (none: the latest sample at or before t_k; none at all, before
the stream starts: every feature 0). The features of a window (FEATURES):
  mean, std (population), min, max  the level and spread of the torque, Nm
  last                              the newest sample, Nm
  last_minus_first                  the change over the window, Nm
  slope                             least-squares slope against tactile_t, Nm/s (0 for < 2
                                    distinct times)
  mean_abs_diff, max_abs_diff       the sample-to-sample steps, Nm (0 for < 2 samples)
  sign_changes_per_s                how often the steps change sign, per second of history:
                                    a stripped drive ratchets, a detachable screw turns smoothly
They are standardised with the training windows' mean and std (std 0: 1).

Training: every complete step (the first k with t_k - tactile_t[0] >= history_s, and on) of the
training episodes (SPLIT.json's "train" list with --split, else every .hdf5 file of --train),
label = labels/affordance at the step, class-balanced sample weights, L2 1e-3 on every
parameter (the bias too, so that Newton's Hessian is positive definite even for separable
data), fitted by full-batch Newton with a backtracking line search: deterministic, and a few
iterations for 50k windows. A class absent from training gets probability 0.

Output, for every .hdf5 file of --test (sorted by name):
  OUT/online_steps.jsonl  one line per episode, as craft eval writes it: name, torque_condition,
                          t_s, truth, first_complete_step, probabilities [T][3] (every step,
                          partial windows included), states (the online filter's confirmed z)
  OUT/eval.json           the per-step confusion [true][pred] (argmax of the probabilities) and
                          accuracy over the complete steps taken every data.val_stride_s
Exit 1 on a missing or malformed input (naming it), 2 on a usage error.
"""
import argparse
import json
import os
import sys

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one thread: bit-identical sums from run to run

import h5py  # noqa: E402
import numpy as np  # noqa: E402

# The report's file helpers: one Problem, one atomic write, one JSON reader for both scripts.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from unfastening_report import Problem, load_json, write_atomic  # noqa: E402

SCRIPT = "unfastening_baseline.py"
MODEL = "logistic_window_stats"
LABELS = ["no-contact", "success", "failure"]
FEATURES = ["mean", "std", "min", "max", "last", "last_minus_first", "slope", "mean_abs_diff",
            "max_abs_diff", "sign_changes_per_s"]
L2 = 1e-3
ONLINE_DEFAULTS = {"ema_alpha": 0.3, "duration_ms": 120.0}  # craft's OnlineFilterConfig
VAL_STRIDE_DEFAULT_S = 0.1  # craft's EstimatorConfig data.val_stride_s


def history_config(config, path):
    """(history_s, online filter, val_stride_s) from an estimator config; Problem naming the
    missing part, so a policy config or a typo is caught before any episode is read."""
    signals = config.get("signals") if isinstance(config, dict) else None
    if not isinstance(signals, dict):
        raise Problem(f"{path}: expected an estimator config with a \"signals\" object, found "
                      f"{'none' if signals is None else type(signals).__name__}")
    try:
        frame = float(signals["frame_length_s"])
        frames = int(signals["num_frames"])
        hop = float(signals.get("frame_hop_s", 0.0)) or frame
    except (KeyError, TypeError, ValueError) as error:
        raise Problem(f"{path}: signals: expected frame_length_s and num_frames numbers, found "
                      f"{error!r}") from None
    if not (frame > 0 and frames >= 1 and hop > 0):
        raise Problem(f"{path}: signals: expected frame_length_s > 0, num_frames >= 1, "
                      f"frame_hop_s >= 0, found {frame}, {frames}, {signals.get('frame_hop_s')}")
    online = dict(ONLINE_DEFAULTS)
    try:
        online.update({k: float(v) for k, v in (config.get("online") or {}).items()
                       if k in online})
        stride = float((config.get("data") or {}).get("val_stride_s", VAL_STRIDE_DEFAULT_S))
    except (AttributeError, TypeError, ValueError) as error:
        raise Problem(f"{path}: expected numbers for online.ema_alpha, online.duration_ms and "
                      f"data.val_stride_s, found {error}") from None
    return frame + (frames - 1) * hop, online, stride


def episode_files(folder):
    """The folder's .hdf5 episode files, sorted by name (hidden temporaries left out)."""
    if not os.path.isdir(folder):
        raise Problem(f"{folder}: expected a folder of .hdf5 episodes, found no such folder")
    names = sorted(n for n in os.listdir(folder) if n.endswith(".hdf5") and not n.startswith("."))
    if not names:
        raise Problem(f"{folder}: expected .hdf5 episode files, found none")
    return [os.path.join(folder, n) for n in names]


def split_files(folder, split_path):
    """The training episodes SPLIT.json's "train" list names, in its order."""
    split = load_json(split_path, "a split.json with a \"train\" list")
    names = split.get("train") if isinstance(split, dict) else None
    if not isinstance(names, list) or not names:
        raise Problem(f"{split_path}: expected a non-empty \"train\" list of episode names, "
                      f"found {names!r}")
    paths = [os.path.join(folder, str(n)) for n in names]
    for path in paths:
        if not os.path.isfile(path):
            raise Problem(f"{path}: expected the episode named in {split_path}, found no such "
                          "file")
    return paths


def read_episode(path):
    """The arrays the baseline needs from one episode file; Problem naming what is missing."""
    try:
        with h5py.File(path, "r") as f:
            if "observations/tactile" not in f or "observations/tactile_t" not in f:
                raise Problem(f"{path}: expected a torque stream (observations/tactile and "
                              "observations/tactile_t), found none")
            tactile = np.asarray(f["observations/tactile"], dtype=np.float64)
            tactile_t = np.asarray(f["observations/tactile_t"], dtype=np.float64)
            t = np.asarray(f["observations/t"], dtype=np.float64)
            labels = np.asarray(f["labels/affordance"], dtype=np.int64)
            condition = f.attrs.get("torque_condition", "")
    except KeyError as error:
        raise Problem(f"{path}: expected observations/t and labels/affordance, found "
                      f"{error}") from None
    except OSError as error:
        raise Problem(f"{path}: expected an HDF5 episode, found {error}") from None
    if tactile.ndim < 1 or tactile.shape[0] == 0 or tactile.size != tactile.shape[0]:
        raise Problem(f"{path}: observations/tactile: expected [N, 1, 1] torque samples with "
                      f"N > 0, found shape {list(tactile.shape)}")
    if tactile_t.shape != (tactile.shape[0],) or t.shape != labels.shape or t.ndim != 1:
        raise Problem(f"{path}: expected one tactile_t per torque sample and one label per step, "
                      f"found {tactile_t.shape[0]} times for {tactile.shape[0]} samples, "
                      f"{labels.shape[0]} labels for {t.shape[0]} steps")
    if labels.size and (labels.min() < 0 or labels.max() >= len(LABELS)):
        raise Problem(f"{path}: labels/affordance: expected values 0, 1, 2, found "
                      f"{int(labels.min())}..{int(labels.max())}")
    if isinstance(condition, bytes):
        condition = condition.decode()
    return {"name": os.path.basename(path), "torque": tactile.reshape(-1), "tactile_t": tactile_t,
            "t": t, "labels": labels, "torque_condition": str(condition)}


def first_complete_step(episode, history_s):
    """The first step whose history holds history_s of torque (len(t) when none does)."""
    return int(np.argmax(np.append(episode["t"] - episode["tactile_t"][0] >= history_s, True)))


def window_bounds(tactile_t, t, history_s):
    """[lo, hi) sample ranges of the windows t_k - history_s < tactile_t <= t_k; an empty window
    after the stream has started takes the latest sample at or before t_k."""
    hi = np.searchsorted(tactile_t, t, side="right")
    lo = np.searchsorted(tactile_t, t - history_s, side="right")
    lo = np.where((hi == lo) & (hi > 0), hi - 1, lo)
    return lo, hi


def window_features(episode, history_s):
    """FEATURES of every step's window, [T, len(FEATURES)], vectorised over a padded
    [T, longest window] matrix so 50k windows take well under a second."""
    torque, times = episode["torque"], episode["tactile_t"]
    lo, hi = window_bounds(times, episode["t"], history_s)
    n = hi - lo
    width = max(int(n.max()), 2)
    column = np.arange(width)
    index = np.minimum(lo[:, None] + column, torque.size - 1)
    mask = column < n[:, None]
    x, tau = torque[index], times[index]
    count = np.maximum(n, 1)
    mean = np.where(mask, x, 0).sum(1) / count
    centred = np.where(mask, x - mean[:, None], 0)
    std = np.sqrt((centred ** 2).sum(1) / count)
    tau_c = np.where(mask, tau - (np.where(mask, tau, 0).sum(1) / count)[:, None], 0)
    spread = (tau_c ** 2).sum(1)
    slope = np.where(spread > 0, (tau_c * centred).sum(1) / np.where(spread > 0, spread, 1), 0)
    last = x[np.arange(len(n)), np.maximum(n - 1, 0)]
    d = np.diff(x, axis=1)
    d_mask = column[:-1] < (n - 1)[:, None]
    abs_d = np.where(d_mask, np.abs(d), 0)
    sign = np.sign(np.where(d_mask, d, 0))
    changes = ((sign[:, 1:] * sign[:, :-1]) < 0).sum(1)
    features = np.stack([
        mean, std, np.where(mask, x, np.inf).min(1), np.where(mask, x, -np.inf).max(1), last,
        last - x[:, 0], slope, abs_d.sum(1) / np.maximum(n - 1, 1), abs_d.max(1),
        changes / history_s], axis=1)
    features[n == 0] = 0.0
    return features


def training_set(paths, history_s):
    """(features, labels) of every complete step of the training episodes."""
    xs, ys = [], []
    for path in paths:
        episode = read_episode(path)
        first = first_complete_step(episode, history_s)
        xs.append(window_features(episode, history_s)[first:])
        ys.append(episode["labels"][first:])
    x, y = np.concatenate(xs), np.concatenate(ys)
    if y.size == 0:
        raise Problem(f"{os.path.dirname(paths[0]) or '.'}: expected training episodes longer "
                      f"than the history of {history_s:g} s, found no complete step")
    return x, y


def softmax(logits):
    """Row-wise softmax, shifted by the row maximum so no exp overflows."""
    z = np.exp(logits - logits.max(axis=1, keepdims=True))
    return z / z.sum(axis=1, keepdims=True)


def fit_logistic(z, y, classes, weights, l2=L2, tolerance=1e-9, max_iterations=100):
    """(weights [d, C], Newton iterations, largest gradient component at the end) of the
    weighted multinomial logistic regression on the design matrix z (bias column included)
    over `classes`, by Newton's method with a backtracking (Armijo) line search: the objective
    sum(w * cross-entropy) / sum(w) + l2/2 |W|^2 is strictly convex, so the Hessian is positive
    definite and the fit is deterministic and converges in a few steps."""
    d, c = z.shape[1], len(classes)
    targets = (y[:, None] == np.asarray(classes)[None, :]).astype(np.float64)
    w = weights / weights.sum()

    def objective(theta):
        logits = z @ theta
        log_p = logits - logits.max(1, keepdims=True)
        log_p -= np.log(np.exp(log_p).sum(1, keepdims=True))
        return -(w * (targets * log_p).sum(1)).sum() + 0.5 * l2 * (theta ** 2).sum()

    def gradient_of(theta):
        p = softmax(z @ theta)
        return p, z.T @ (w[:, None] * (p - targets)) + l2 * theta

    theta = np.zeros((d, c))
    value = objective(theta)
    p, gradient = gradient_of(theta)
    iterations = 0
    while iterations < max_iterations and np.abs(gradient).max() >= tolerance:
        hessian = np.empty((c, d, c, d))
        for a in range(c):
            for b in range(c):
                s = w * p[:, a] * ((a == b) - p[:, b])
                hessian[a, :, b, :] = (z * s[:, None]).T @ z
        hessian = hessian.reshape(c * d, c * d) + l2 * np.eye(c * d)
        step = np.linalg.solve(hessian, gradient.T.reshape(-1)).reshape(c, d).T
        decrease, rate = float((gradient * step).sum()), 1.0  # -directional derivative, > 0
        while True:
            candidate = theta - rate * step
            new_value = objective(candidate)
            if new_value <= value - 1e-4 * rate * decrease or rate < 1e-10:
                break
            rate *= 0.5
        if rate < 1e-10:
            break  # no further decrease in floating point: as converged as it gets
        theta, value = candidate, new_value
        p, gradient = gradient_of(theta)
        iterations += 1
    return theta, iterations, float(np.abs(gradient).max())


class Model:
    """Standardisation and the logistic regression's weights over the classes seen in
    training; predict() gives [n, 3] probabilities with absent classes at 0."""

    def __init__(self, x, y):
        self.mean = x.mean(axis=0)
        std = x.std(axis=0)
        self.std = np.where(std > 0, std, 1.0)
        self.classes = sorted(int(c) for c in np.unique(y))
        counts = np.bincount(y, minlength=len(LABELS))
        weights = y.size / (len(self.classes) * counts[y])
        self.theta, self.iterations, self.max_gradient = fit_logistic(
            self.design(x), y, self.classes, weights)

    def design(self, x):
        """Standardised features and a bias column."""
        return np.hstack([(x - self.mean) / self.std, np.ones((x.shape[0], 1))])

    def predict(self, x):
        p = np.zeros((x.shape[0], len(LABELS)))
        p[:, self.classes] = softmax(self.design(x) @ self.theta)
        return p


def online_filter(probabilities, times_s, first, ema_alpha, duration_ms):
    """The confirmed z per step, as craft's AffordanceFilter (src/estimator/online_filter.cpp)
    gives it: 0 before the first complete step (nothing fed), then an EMA of the probabilities
    whose leader must lead for duration_ms before it becomes the state."""
    states = [0] * len(times_s)
    smoothed, candidate, since, state = None, 0, 0.0, 0
    for k in range(first, len(times_s)):
        p = np.asarray(probabilities[k], dtype=np.float64)
        smoothed = p.copy() if smoothed is None else ema_alpha * p + (1.0 - ema_alpha) * smoothed
        leader = int(np.argmax(smoothed))
        if k == first or leader != candidate:
            candidate, since = leader, float(times_s[k])
        if candidate != state and (float(times_s[k]) - since) * 1000.0 >= duration_ms - 1e-6:
            state = candidate
        states[k] = state
    return states


def scored_steps(times_s, first, stride_s):
    """The complete steps craft eval scores: the first, then each at least stride_s after the
    last one taken (datasets/estimator_dataset.cpp pick_steps)."""
    steps, next_s = [], -1e300
    for k in range(first, len(times_s)):
        if times_s[k] >= next_s - 1e-9:
            steps.append(k)
            next_s = times_s[k] + stride_s
    return steps


def evaluate(model, paths, history_s, online, stride_s):
    """(online_steps.jsonl lines, 3x3 confusion counts) over the test episodes."""
    lines, confusion = [], np.zeros((len(LABELS), len(LABELS)), dtype=np.int64)
    for path in paths:
        episode = read_episode(path)
        first = first_complete_step(episode, history_s)
        p = model.predict(window_features(episode, history_s))
        states = online_filter(p, episode["t"], first, online["ema_alpha"],
                               online["duration_ms"])
        for k in scored_steps(episode["t"], first, stride_s):
            confusion[episode["labels"][k], int(np.argmax(p[k]))] += 1
        lines.append(json.dumps({
            "name": episode["name"], "torque_condition": episode["torque_condition"],
            "t_s": episode["t"].tolist(), "truth": episode["labels"].tolist(),
            "first_complete_step": first, "probabilities": p.tolist(), "states": states}))
    return lines, confusion


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog=SCRIPT, description=__doc__.split("\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--train", required=True, help="folder of training episodes (.hdf5)")
    parser.add_argument("--test", required=True, help="folder of test episodes (.hdf5)")
    parser.add_argument("--config", required=True,
                        help="estimator config.json (signals, online, data.val_stride_s)")
    parser.add_argument("--out", required=True, help="folder for eval.json, online_steps.jsonl")
    parser.add_argument("--split", help="split.json: train on its \"train\" list only")
    return parser.parse_args(argv)


def run(args):
    history_s, online, stride_s = history_config(load_json(args.config, "an estimator config"),
                                                 args.config)
    train = (split_files(args.train, args.split) if args.split else episode_files(args.train))
    test = episode_files(args.test)
    x, y = training_set(train, history_s)
    model = Model(x, y)
    if model.max_gradient > 1e-6:
        print(f"{SCRIPT}: warning: the fit stopped after {model.iterations} Newton steps with "
              f"a gradient of {model.max_gradient:.2g}", file=sys.stderr)
    lines, confusion = evaluate(model, test, history_s, online, stride_s)
    total = int(confusion.sum())
    if total == 0:
        raise Problem(f"{args.test}: expected test episodes longer than the history of "
                      f"{history_s:g} s, found no complete step")
    accuracy = float(np.trace(confusion)) / total
    os.makedirs(args.out, exist_ok=True)
    write_atomic(os.path.join(args.out, "online_steps.jsonl"), "".join(l + "\n" for l in lines))
    result = {
        "model": MODEL, "labels": LABELS, "confusion": confusion.tolist(), "accuracy": accuracy,
        "num_samples": total, "num_episodes": len(test), "history_s": history_s,
        "features": FEATURES, "data_dir": args.test, "val_stride_s": stride_s,
        "online": online, "train_episodes": len(train), "train_samples": int(y.size),
        "trained_classes": [LABELS[c] for c in model.classes],
        "fit": {"method": "newton", "l2": L2, "iterations": model.iterations,
                "max_gradient": model.max_gradient}}
    write_atomic(os.path.join(args.out, "eval.json"), json.dumps(result, indent=2) + "\n")
    print(f"{MODEL}: {total} steps of {len(test)} test episodes, accuracy {accuracy:.3f} "
          f"-> {os.path.join(args.out, 'eval.json')}")


def main(argv=None):
    args = parse_args(argv)
    try:
        run(args)
    except Problem as error:
        print(f"{SCRIPT}: {error}", file=sys.stderr)
        return 1
    except OSError as error:
        print(f"{SCRIPT}: {error.filename or args.out}: expected a writable output, found "
              f"{error.strerror or error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
