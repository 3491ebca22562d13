"""craft.Runtime against craft_runtime_replay on the same bundle and episode, step by step, and
its refusals. The bundles are the conftest's: a toy estimator with an external policy and a
recovery, and a toy CACT(SA) with a camera."""
import bisect
import shutil
import threading
import time

import numpy as np
import pytest

import craft
from conftest import REPLAY, run

RESET_AFTER_S = 1.0  # craft_runtime_replay's default --reset-after


def replay_in_python(runtime, episode):
    """Steps `runtime` over `episode` exactly as craft_runtime_replay does; returns the results."""
    runtime.reset()
    ends = episode.tactile_step_ends()
    results, await_since = [], None
    for t in range(episode.num_steps):
        time_s = episode.t[t]
        torque_reset = False
        if results and results[-1].mode == "await_reset":
            await_since = time_s if await_since is None else await_since
            torque_reset = time_s - await_since >= RESET_AFTER_S
        else:
            await_since = None
        images = {name: frames[t] for name, frames in episode.images.items()}
        results.append(runtime.step(time_s, episode.qpos[t], qvel=episode.qvel[t],
                                    tactile=episode.tactile[(ends[t - 1] if t else 0):ends[t]],
                                    images=images, nominal_action=episode.action[t],
                                    torque_reset=torque_reset))
    return results


def replay_trace(bundle, episode_path, tmp_path):
    trace = tmp_path / "trace.csv"
    run(REPLAY, bundle, episode_path, "--trace", trace)
    return np.genfromtxt(trace, delimiter=",", names=True, dtype=None, encoding="utf-8")


@pytest.mark.parametrize("kind", ["external", "act"])
def test_steps_equal_craft_runtime_replay(bundles, dataset, tmp_path, kind):
    episode_path = dataset / "episode_1.hdf5"  # insufficient torque: failures and a recovery
    trace = replay_trace(bundles[kind], episode_path, tmp_path)
    runtime = craft.Runtime(bundles[kind])
    assert runtime.info.policy == kind
    results = replay_in_python(runtime, craft.read_episode(episode_path))
    assert len(results) == len(trace)
    actions = np.stack([r.action for r in results])
    expected = np.stack([trace[f"action_{j}"] for j in range(runtime.info.action_dim)], axis=1)
    np.testing.assert_array_equal(actions, expected.astype(np.float32))
    assert [r.mode for r in results] == list(trace["mode"])
    assert [r.z for r in results] == list(trace["z"])
    probabilities = np.stack([r.z_probabilities for r in results])
    expected = np.stack([trace[n] for n in ("p_no_contact", "p_success", "p_failure")], axis=1)
    np.testing.assert_array_equal(probabilities, expected.astype(np.float32))
    # Every flag but deadline_miss, which says how busy the machine was in that run.
    timing = 1 << 4
    flags = [sum(1 << b for b in range(12) if _flag(b) in r.flags) & ~timing for r in results]
    assert flags == [int(f) & ~timing for f in trace["flags"]]
    if kind == "external":
        assert {"policy", "recovery"} <= set(trace["mode"]), "the fixture should recover"


def _flag(bit):
    return ["held", "tactile_missing", "non_finite_input", "non_finite_output", "deadline_miss",
            "image_missing", "warming_up", "sensor_frozen", "sensor_saturated", "sensor_missing",
            "clock_fault", "safe_stop"][bit]


def test_two_runtimes_in_two_threads(bundles, dataset):
    episode = craft.read_episode(dataset / "episode_3.hdf5")
    alone = [r.action for r in replay_in_python(craft.Runtime(bundles["act"]), episode)]
    outputs, errors = {}, []

    def work(name):
        try:
            outputs[name] = [r.action for r in
                             replay_in_python(craft.Runtime(bundles["act"]), episode)]
        except Exception as e:  # reported below, not lost in the thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(n,)) for n in ("a", "b")]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors, errors
    for name in ("a", "b"):
        np.testing.assert_array_equal(np.stack(outputs[name]), np.stack(alone))


def test_step_releases_the_gil(bundles, dataset):
    """While one thread is inside step() (a policy forward of milliseconds), another thread runs
    Python: its timestamps fall inside the step's C++ time, which a held GIL would forbid."""
    episode = craft.read_episode(dataset / "episode_2.hdf5")
    rt = craft.Runtime(bundles["act"])
    rt.reset()
    steps, ticks, done = [], [], threading.Event()

    def stepper():
        ends = episode.tactile_step_ends()
        for t in range(30):
            r = rt.step(episode.t[t], episode.qpos[t], qvel=episode.qvel[t],
                        tactile=episode.tactile[(ends[t - 1] if t else 0):ends[t]],
                        images={"global": episode.images["global"][t]})
            end = time.perf_counter()  # the C++ step ended just before: its span is known
            steps.append((end - r.latency_ms / 1e3, end))
        done.set()

    thread = threading.Thread(target=stepper)
    thread.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0)  # yields the GIL to the stepper between ticks
    thread.join()
    inside = sum(bisect.bisect_left(ticks, b) > bisect.bisect_right(ticks, a) for a, b in steps)
    assert inside >= len(steps) // 2, f"Python ran inside {inside} of {len(steps)} steps"


@pytest.fixture
def runtime(bundles):
    rt = craft.Runtime(bundles["external"])
    rt.reset()
    return rt


def test_info_describes_the_bundle(runtime):
    info = runtime.info
    assert info.action_dim == 16 and info.control_rate_hz == 50.0
    assert info.estimator == "cwt_cnn" and info.policy == "external"
    assert info.class_names == list(craft.AFFORDANCES)
    assert info.tactile_channels == 10 and info.on_sensor_fault == "hold"
    assert info.tactile_sample_shape == [2, 5]
    assert info.tactile_sensor_names == ["sensor_0", "sensor_1"]


@pytest.mark.parametrize("kwargs,message", [
    (dict(qpos=np.zeros(16, dtype=np.int32)), "qpos: expected a float32 or float64 array"),
    (dict(qpos=np.zeros(15, dtype=np.float32)), r"qpos: expected \[16\].*found \[15\]"),
    (dict(qvel=np.zeros((16, 1))), r"qvel: expected \[16\].*found \[16, 1\]"),
    (dict(tactile=np.zeros((20, 10), dtype=np.float32)),
     r"tactile: expected \[n, 2, 5\].*found \[20, 10\]"),
    (dict(tactile=np.zeros((20, 2, 5), dtype=np.float16)), "tactile: .*found float16"),
    (dict(nominal_action="forward"), "nominal_action: expected a float32 or float64 array"),
])
def test_bad_arguments_raise_value_error(runtime, kwargs, message):
    args = dict(qpos=np.zeros(16, dtype=np.float32))
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        runtime.step(0.0, **args)


def test_one_runtime_from_two_threads_takes_one_call_at_a_time(bundles, dataset):
    episode = craft.read_episode(dataset / "episode_1.hdf5")
    rt = craft.Runtime(bundles["act"])
    rt.reset()
    ends, errors, results = episode.tactile_step_ends(), [], []

    def work(offset):
        try:
            for t in range(offset, episode.num_steps, 2):
                results.append(rt.step(episode.t[t], episode.qpos[t], qvel=episode.qvel[t],
                                       tactile=episode.tactile[(ends[t - 1] if t else 0):ends[t]],
                                       images=[episode.images["global"][t]]))
        except Exception as e:  # reported below, not lost in the thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in (0, 1)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors, errors
    assert len(results) == episode.num_steps
    assert all(r.action.shape == (16,) and np.isfinite(r.action).all() for r in results)


def test_bad_options_raise_value_error(bundles):
    with pytest.raises(ValueError, match=r"threads: expected an integer in \[1, 4096\]"):
        craft.Runtime(bundles["external"], threads=10**6)
    with pytest.raises(ValueError, match="deadline_ms"):
        craft.Runtime(bundles["external"], deadline_ms=-1.0)


def test_bad_images_raise_value_error(bundles):
    rt = craft.Runtime(bundles["act"])
    rt.reset()
    q = np.zeros(16, dtype=np.float32)
    with pytest.raises(ValueError, match=r"images\['global'\]: expected a uint8 array"):
        rt.step(0.0, q, images={"global": np.zeros((8, 10, 3), dtype=np.float32)})
    with pytest.raises(ValueError, match=r"images\['global'\]: expected \[H, W, 3\]"):
        rt.step(0.0, q, images=[np.zeros((8, 10), dtype=np.uint8)])
    with pytest.raises(ValueError, match="images: expected 1 frames"):
        rt.step(0.0, q, images=[])
    for wrong in ("global", 5):
        with pytest.raises(ValueError, match="images: expected a dict by camera name"):
            rt.step(0.0, q, images=wrong)
    assert "image_missing" in rt.step(0.0, q, images={}).flags
    frame = np.zeros((8, 10, 3), dtype=np.uint8)
    # A misspelt camera is a missing one: flagged, the command held, never silently used.
    typo = rt.step(0.02, q, images={"globl": frame})
    assert {"image_missing", "held"} <= set(typo.flags), typo.flags
    assert "image_missing" not in rt.step(0.04, q, images=(frame,)).flags
    assert "image_missing" not in rt.step(0.06, q, images={"global": frame, "wrist": frame}).flags


def test_non_finite_input_holds_the_command(runtime):
    q = np.full(16, 0.25, dtype=np.float32)
    first = runtime.step(0.0, q, tactile=np.full((20, 2, 5), 40.0, dtype=np.float32),
                         nominal_action=q)
    q_nan = q.copy()
    q_nan[3] = np.nan
    held = runtime.step(0.02, q_nan, tactile=np.full((20, 2, 5), 40.0, dtype=np.float32),
                        nominal_action=q + 1)
    assert {"held", "non_finite_input"} <= set(held.flags), held.flags
    np.testing.assert_array_equal(held.action, first.action)


def test_a_missing_bundle_raises_bundle_error(tmp_path):
    with pytest.raises(craft.BundleError) as info:
        craft.Runtime(tmp_path / "nothing")
    assert info.value.code == "not_found" and "nothing" in str(info.value)


def test_a_tampered_bundle_raises_bundle_error(bundles, tmp_path):
    copy = tmp_path / "bundle"
    shutil.copytree(bundles["external"], copy)
    weights = copy / "estimator" / "weights.pt"
    data = bytearray(weights.read_bytes())
    data[len(data) // 2] ^= 0xFF
    weights.write_bytes(bytes(data))
    with pytest.raises(craft.BundleError) as info:
        craft.Runtime(copy)
    assert info.value.code == "corrupt" and "weights.pt" in str(info.value)
    (copy / "manifest.json").unlink()
    with pytest.raises(craft.BundleError, match="manifest.json"):
        craft.Runtime(copy)
