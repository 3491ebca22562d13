"""craft.read_episode / write_episode / validate_episode, checked with h5py (Debian's) as the
independent reader of the files."""
import h5py
import numpy as np
import pytest

import craft
from conftest import synthetic_episode


def test_write_then_read_round_trips(tmp_path):
    episode = synthetic_episode(steps=30)
    path = tmp_path / "episode.hdf5"
    craft.write_episode(path, episode)
    with h5py.File(path, "r") as f:  # the file as any HDF5 reader sees it
        np.testing.assert_array_equal(f["/observations/qpos"][()], episode.qpos)
        np.testing.assert_array_equal(f["/observations/tactile"][()], episode.tactile)
        np.testing.assert_array_equal(f["/observations/images/global"][()],
                                      episode.images["global"])
        np.testing.assert_array_equal(f["/labels/affordance"][()], episode.labels)
        assert f.attrs["tactile_rate_hz"] == 1000.0
    back = craft.read_episode(path)
    for name in ("qpos", "qvel", "action", "tactile", "t", "tactile_t", "labels"):
        np.testing.assert_array_equal(getattr(back, name), getattr(episode, name), err_msg=name)
    assert back.qpos.dtype == np.float32 and back.t.dtype == np.float64
    assert back.labels.dtype == np.uint8
    np.testing.assert_array_equal(back.images["global"], episode.images["global"])
    assert back.attrs["torque_condition"] == "sufficient" and back.attrs["sim"] is True
    assert back.attrs["craft_format"] == 1  # the paper's skin needs nothing of version 2
    assert craft.validate_episode(path) == []
    assert craft.read_episode(path, images=False).images == {}


def test_another_skin_round_trips_with_its_layout_and_names(tmp_path):
    # An AnySkin-class pad: 1 sensor x 5 three-axis magnetometers, with a layout per sensor.
    e = synthetic_episode(steps=20, images=False)
    rng = np.random.default_rng(3)
    e.tactile = rng.normal(size=(e.tactile.shape[0], 1, 5, 3)).astype(np.float32)
    e.tactile_layout_mm = np.arange(10, dtype=np.float32).reshape(1, 5, 2)
    e.tactile_names = ["anyskin"]
    path = tmp_path / "anyskin.hdf5"
    craft.write_episode(path, e)
    with h5py.File(path, "r") as f:
        assert f.attrs["craft_format"] == 2
        np.testing.assert_array_equal(f["/observations/tactile"][()], e.tactile)
        assert [n.decode() for n in f["/observations/tactile_names"][()]] == ["anyskin"]
    back = craft.read_episode(path)
    np.testing.assert_array_equal(back.tactile, e.tactile)
    np.testing.assert_array_equal(back.tactile_layout_mm, e.tactile_layout_mm)
    assert back.tactile_names == ["anyskin"] and back.attrs["craft_format"] == 2
    e.tactile_names = ["a", "b"]
    problems = craft.validate_episode(e)
    assert [p.object for p in problems] == ["/observations/tactile_names"]
    assert "expected 1 sensor names" in str(problems[0])


def test_keywords_and_float64_inputs_are_accepted(tmp_path):
    e = synthetic_episode(steps=20, images=False)
    craft.write_episode(tmp_path / "e.hdf5", qpos=e.qpos.astype(np.float64), qvel=e.qvel,
                        action=np.asfortranarray(e.action), tactile=e.tactile, t=e.t,
                        tactile_t=e.tactile_t, labels=e.labels.astype(np.int64), attrs=e.attrs)
    back = craft.read_episode(tmp_path / "e.hdf5")
    np.testing.assert_array_equal(back.qpos, e.qpos)
    np.testing.assert_array_equal(back.action, e.action)


def test_tactile_step_ends_follow_the_timestamps():
    e = synthetic_episode(steps=10, images=False)
    # Sample s is stamped (s + 1) ms - 1 us, so step t (at t / 50 s) owns samples below 20 t.
    np.testing.assert_array_equal(e.tactile_step_ends(), 20 * np.arange(10))


def test_an_invalid_episode_is_refused_with_every_problem(tmp_path):
    e = synthetic_episode(steps=20, images=False)
    e.labels = e.labels.copy()
    e.labels[3] = 7
    e.action = e.action[:-2]
    e.qpos = e.qpos.copy()
    e.qpos[0, 0] = np.nan
    path = tmp_path / "bad.hdf5"
    with pytest.raises(craft.EpisodeError) as info:
        craft.write_episode(path, e)
    objects = {p.object for p in info.value.problems}
    assert {"/labels/affordance", "/action", "/observations/qpos"} <= objects, objects
    assert not path.exists() and list(tmp_path.iterdir()) == []  # nothing, not a partial file
    assert isinstance(info.value, ValueError) and isinstance(info.value, craft.Error)
    problems = craft.validate_episode(e)
    assert {p.object for p in problems} == objects
    assert all(p.expected and p.found for p in problems)


def test_a_broken_file_lists_its_problems(tmp_path):
    path = tmp_path / "broken.hdf5"
    craft.write_episode(path, synthetic_episode(steps=20, images=False))
    with h5py.File(path, "r+") as f:
        del f["/action"]
        f["/action"] = np.zeros((20, 16, 2), dtype=np.float32)
        f.attrs["tactile_rate_hz"] = -5.0
    problems = craft.validate_episode(path)
    assert {p.object for p in problems} >= {"/action", "attribute tactile_rate_hz"}, problems
    action = next(p for p in problems if p.object == "/action")
    assert "[20, 16, 2]" in action.found and str(action).startswith(str(path))
    with pytest.raises(craft.EpisodeError) as info:
        craft.read_episode(path)
    assert info.value.file == str(path)
    assert [str(p) for p in info.value.problems] == [str(p) for p in problems]
    assert str(path) in str(info.value)


def test_a_missing_file_raises_episode_error(tmp_path):
    with pytest.raises(craft.EpisodeError) as info:
        craft.read_episode(tmp_path / "nothing.hdf5")
    assert info.value.problems and "nothing.hdf5" in str(info.value)


@pytest.mark.parametrize("fields,message", [
    (dict(labels=np.zeros(20, dtype=np.float32)), "labels: expected an integer array"),
    (dict(qpos=np.zeros((20, 16), dtype=np.int16)), "qpos: expected a float32 or float64"),
    (dict(images={"global": np.zeros((20, 8, 10, 3), dtype=np.float32)}),
     r"images\['global'\]: expected a uint8 array, found float32"),
    (dict(attrs={"rate": 5}), "attrs: unknown key 'rate'"),
    (dict(attrs={"sim": "yes"}), "attrs: sim: expected True or False, found 'yes'"),
    (dict(attrs={"craft_format": 2.5}), "attrs: craft_format: expected an integer, found 2.5"),
    (dict(attrs={"task": None}), "attrs: task: expected a string, found None"),
    (dict(labels=np.full(20, 2**63 + 5, dtype=np.uint64)),
     "labels: expected values 0..2, found 9223372036854775813 at 0"),
])
def test_wrong_types_raise_value_error(tmp_path, fields, message):
    e = synthetic_episode(steps=20, images=False)
    for key, value in fields.items():
        setattr(e, key, value)
    with pytest.raises(ValueError, match=message):
        craft.write_episode(tmp_path / "e.hdf5", e)


def test_integer_times_and_numpy_attrs_are_taken_as_numbers(tmp_path):
    e = synthetic_episode(steps=20, images=False)
    e.t = list(range(20))  # whole seconds, as a plain list: read, then checked as times
    assert {p.object for p in craft.validate_episode(e)} == {"/observations/t"}
    e.t = [x / 50 for x in range(20)]
    e.attrs = dict(e.attrs, craft_format=np.int64(1), control_rate_hz=np.float64(50.0))
    craft.write_episode(tmp_path / "e.hdf5", e)
    np.testing.assert_array_equal(craft.read_episode(tmp_path / "e.hdf5").t, np.arange(20) / 50)
    craft.write_episode(tmp_path / "f.hdf5", e, image_gzip_level=0)
    with pytest.raises(ValueError, match="image_gzip_level: expected 0 .* to 9, found 99"):
        craft.write_episode(tmp_path / "g.hdf5", e, image_gzip_level=99)
