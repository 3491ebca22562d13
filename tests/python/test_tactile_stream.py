"""craft.TactileStream against `craft transform` (the offline C++ path) on the same episode."""
import json
import threading

import numpy as np
import pytest

import craft
from conftest import CLI, run, synthetic_episode

TACTILE = {"num_scales": 16, "image_height": 16, "image_width": 16, "frame_hop_s": 0.064,
           "aggregation": "rms", "sa_height": 12, "sa_width": 12}


def stream_through(stream, episode, step):
    """Pushes each control step's samples up to `step`, as the replay does; its outputs."""
    ends = episode.tactile_step_ends()
    for t in range(step + 1):
        out = stream.step(episode.tactile[(ends[t - 1] if t else 0):ends[t]])
    return out


def assert_equals_transform(out, folder, step):
    """The stream's outputs equal `craft transform --step step`'s .npy files in `folder`."""
    for name, got in (("scalograms", out.scalograms), ("bandpassed", out.bandpassed),
                      ("sa", out.sa_images)):
        expected = np.load(folder / f"step{step}_{name}.npy")
        assert got.shape == expected.shape, name
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6, err_msg=name)


@pytest.mark.parametrize("step", [3, 40, 79])
def test_stream_equals_craft_transform(tmp_path, step):
    episode = synthetic_episode(steps=80, images=False, seed=step)
    path = tmp_path / "episode.hdf5"
    craft.write_episode(path, episode)
    (tmp_path / "config.json").write_text(json.dumps({"tactile": TACTILE}))
    run(CLI, "-q", "transform", "--episode", path, "--out", tmp_path / "out", "--step", step,
        "--config", tmp_path / "config.json")

    stream = craft.TactileStream(TACTILE, tactile_rate_hz=1000.0)
    out = stream_through(stream, episode, step)
    assert stream.samples_seen == episode.tactile_step_ends()[step]
    assert_equals_transform(out, tmp_path / "out", step)


def test_another_skin_streams_as_craft_transform_draws_it(tmp_path):
    """A 1 x 4 x 3 grid, per-axis RA: the stream's channels follow the skin and equal the
    offline path on the same episode."""
    base = synthetic_episode(steps=60, images=False, seed=5)
    n = base.tactile.shape[0]
    rng = np.random.default_rng(1)
    tactile = base.tactile[:, :1, :4, None] * np.array([0.2, 0.3, 1.0], dtype=np.float32)
    base.tactile = (tactile + 0.1 * rng.standard_normal((n, 1, 4, 3))).astype(np.float32)
    base.tactile_layout_mm = np.array([[-2, -2], [2, -2], [-2, 2], [2, 2]], dtype=np.float32)
    base.tactile_names = ["pad"]
    path = tmp_path / "grid.hdf5"
    craft.write_episode(path, base)
    settings = dict(TACTILE, ra_source="axes")
    (tmp_path / "config.json").write_text(json.dumps({"tactile": settings}))
    step = 50
    run(CLI, "-q", "transform", "--episode", path, "--out", tmp_path / "out", "--step", step,
        "--config", tmp_path / "config.json")

    assert np.load(tmp_path / "out" / "timeline_frames.npy").shape[1:] == (3, 2, 16, 16)
    # Without --step it picks the step itself, over the skin's three RA groups.
    run(CLI, "-q", "transform", "--episode", path, "--out", tmp_path / "picked",
        "--config", tmp_path / "config.json")
    assert (tmp_path / "picked" / "timeline.png").stat().st_size > 0

    stream = craft.TactileStream(settings, tactile_rate_hz=1000.0, sample_shape=[1, 4, 3],
                                 layout_mm=base.tactile_layout_mm, sensor_names=["pad"])
    assert stream.sample_shape == [1, 4, 3]
    assert stream.ra_groups == ["pad x", "pad y", "pad z"]
    assert stream.sa_images == ["pad"]
    out = stream_through(stream, base, step)
    assert out.scalograms.shape == (3 * 2 * 4, 16, 16)
    assert out.bandpassed.shape == (3, 2, 4 * 256)
    assert_equals_transform(out, tmp_path / "out", step)


def test_craft_transform_picks_the_step_of_a_one_group_skin(tmp_path):
    """A single vibration channel (1 x 1, one RA group): without --step the busiest step is
    picked over that one group, and the files have one group."""
    episode = synthetic_episode(steps=60, images=False, seed=2)
    episode.tactile = np.ascontiguousarray(episode.tactile[:, :1, :1])
    path = tmp_path / "single.hdf5"
    craft.write_episode(path, episode)
    (tmp_path / "config.json").write_text(json.dumps({"tactile": TACTILE}))
    r = run(CLI, "transform", "--episode", path, "--out", tmp_path / "out",
            "--config", tmp_path / "config.json")
    step = int(r.stdout.split("step ")[1].split()[0])
    assert np.load(tmp_path / "out" / f"step{step}_bandpassed.npy").shape[0] == 1
    assert np.load(tmp_path / "out" / "timeline_frames.npy").shape[1:3] == (1, 2)


def test_a_skin_that_does_not_fit_raises_value_error():
    with pytest.raises(ValueError, match=r"sample_shape: expected \[S, M\].*\[2, 5, 2\]"):
        craft.TactileStream(None, 1000.0, sample_shape=[2, 5, 2])
    with pytest.raises(ValueError, match="layout_mm: expected .* required for 16 taxels"):
        craft.TactileStream(None, 1000.0, sample_shape=[1, 16, 3])
    with pytest.raises(ValueError, match=r"layout_mm: expected \[4, 2\] or \[1, 4, 2\].*\[5, 2\]"):
        craft.TactileStream(None, 1000.0, sample_shape=[1, 4], layout_mm=np.zeros((5, 2)))
    with pytest.raises(ValueError, match="ra_source.*magnitude.*1 axis"):
        craft.TactileStream({"ra_source": "axes"}, 1000.0, sample_shape=[1, 1])
    with pytest.raises(ValueError, match="sensor_names: expected a list of str.*found the str 'pad'"):
        craft.TactileStream(None, 1000.0, sample_shape=[1, 1], sensor_names="pad")
    with pytest.raises(ValueError, match="names: expected distinct, non-empty sensor names"):
        craft.TactileStream(None, 1000.0, sample_shape=[2, 1], sensor_names=["a", "a"])
    stream = craft.TactileStream(None, 1000.0, sample_shape=[1, 1])
    with pytest.raises(ValueError, match=r"samples: expected \[n, 1, 1\] values.*found \[3, 2, 5\]"):
        stream.push(np.zeros((3, 2, 5), dtype=np.float32))
    stream.push(np.zeros((3, 1, 1), dtype=np.float32))
    assert stream.samples_seen == 3


def test_shapes_follow_the_config():
    stream = craft.TactileStream(TACTILE, tactile_rate_hz=1000.0)
    out = stream.step(np.full((20, 2, 5), 40.0, dtype=np.float32))
    assert out.scalograms.shape == (2 * 2 * 4, 16, 16)
    assert out.bandpassed.shape == (2, 2, 4 * 256)
    assert out.sa_images.shape == (2, 12, 12)
    assert stream.config["tactile_rate_hz"] == 1000.0
    assert stream.config["aggregation"] == "rms"
    stream.reset()
    assert stream.samples_seen == 0 and stream.frames_completed == 0


def test_bad_settings_and_samples_raise_value_error():
    with pytest.raises(ValueError, match="unknown key.*num_scale"):
        craft.TactileStream({"num_scale": 8}, tactile_rate_hz=1000.0)
    with pytest.raises(ValueError, match="tactile.ra1_high_hz.*Nyquist"):
        craft.TactileStream(None, tactile_rate_hz=300.0)
    with pytest.raises(ValueError, match="tactile_rate_hz"):
        craft.TactileStream()
    stream = craft.TactileStream(None, tactile_rate_hz=1000.0)
    with pytest.raises(ValueError, match=r"samples: expected \[n, 2, 5\].*found \[4, 10\]"):
        stream.push(np.zeros((4, 10), dtype=np.float32))
    with pytest.raises(ValueError, match="samples: expected finite values, found nan"):
        stream.push(np.full((1, 2, 5), np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="found int64"):
        stream.push(np.zeros((1, 2, 5), dtype=np.int64))
    with pytest.raises(ValueError, match="config: expected settings of JSON values"):
        craft.TactileStream({"omega0": float("nan")}, tactile_rate_hz=1000.0)
    with pytest.raises(ValueError, match="tactile_rate_hz: .*found -5"):
        craft.TactileStream(None, tactile_rate_hz=-5.0)
    with pytest.raises(ValueError, match="layout_mm: expected finite values"):
        craft.TactileStream(None, tactile_rate_hz=1000.0, layout_mm=np.full((5, 2), np.nan))
    # numpy numbers are numbers.
    assert craft.TactileStream({"num_scales": np.int64(16)}, 1000.0).config["num_scales"] == 16


def test_one_stream_from_two_threads_takes_one_call_at_a_time():
    stream = craft.TactileStream(None, tactile_rate_hz=1000.0)
    samples = np.full((20, 2, 5), 40.0, dtype=np.float32)

    def feed():
        for _ in range(200):
            stream.step(samples)

    threads = [threading.Thread(target=feed) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert stream.samples_seen == 2 * 200 * 20
