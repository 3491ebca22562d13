"""craft.TactileStream against `craft transform` (the offline C++ path) on the same episode."""
import json
import threading

import numpy as np
import pytest

import craft
from conftest import CLI, run, synthetic_episode

TACTILE = {"num_scales": 16, "image_height": 16, "image_width": 16, "frame_hop_s": 0.064,
           "aggregation": "rms", "sa_height": 12, "sa_width": 12}


@pytest.mark.parametrize("step", [3, 40, 79])
def test_stream_equals_craft_transform(tmp_path, step):
    episode = synthetic_episode(steps=80, images=False, seed=step)
    path = tmp_path / "episode.hdf5"
    craft.write_episode(path, episode)
    (tmp_path / "config.json").write_text(json.dumps({"tactile": TACTILE}))
    run(CLI, "-q", "transform", "--episode", path, "--out", tmp_path / "out", "--step", step,
        "--config", tmp_path / "config.json")

    stream = craft.TactileStream(TACTILE, tactile_rate_hz=1000.0)
    ends = episode.tactile_step_ends()
    for t in range(step + 1):
        out = stream.step(episode.tactile[(ends[t - 1] if t else 0):ends[t]])
    assert stream.samples_seen == ends[step]
    for name, got in (("scalograms", out.scalograms), ("bandpassed", out.bandpassed),
                      ("sa", out.sa_images)):
        expected = np.load(tmp_path / "out" / f"step{step}_{name}.npy")
        assert got.shape == expected.shape, name
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6, err_msg=name)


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
