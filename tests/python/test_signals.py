"""craft.signals against `craft signal` on the same inputs, and its refusals."""
import subprocess

import numpy as np
import pytest

import craft
from conftest import CLI, run


@pytest.fixture(scope="module")
def x():
    rng = np.random.default_rng(3)
    t = np.arange(1024) / 1000.0
    rows = [np.sin(2 * np.pi * 40 * t) + 0.1 * rng.standard_normal(t.size),
            np.cos(2 * np.pi * 110 * t) * np.exp(-3 * t)]
    return np.stack(rows)  # float64 [2, 1024]


def cli_npy(tmp_path, *args):
    out = tmp_path / "out.npy"
    run(CLI, "signal", *args, "--out", out)
    return np.load(out)


def test_cwt_equals_the_cli(tmp_path, x):
    np.save(tmp_path / "x.npy", x)
    expected = cli_npy(tmp_path, "cwt", "--input", tmp_path / "x.npy", "--fs", "1000",
                       "--fmin", "5", "--fmax", "150", "--scales", "24")
    got = craft.signals.cwt(x, fs_hz=1000.0, fmin_hz=5.0, fmax_hz=150.0, num_scales=24)
    assert got.dtype == np.float32 and got.shape == expected.shape == (2, 24, 1024)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)
    # One row, float32, Fortran order and a strided view convert to the same result.
    row = np.asfortranarray(x[:1].astype(np.float32))
    np.testing.assert_allclose(craft.signals.cwt(row[0], 1000.0, 5.0, 150.0, 24), expected[0],
                               atol=1e-6, rtol=0)
    wide = np.zeros((2, 2048))
    wide[:, ::2] = x
    np.testing.assert_allclose(craft.signals.cwt(wide[:, ::2], 1000.0, 5.0, 150.0, 24), expected,
                               atol=1e-6, rtol=0)


def test_cwt_frequencies_are_log_spaced():
    f = craft.signals.cwt_frequencies(1000.0, 5.0, 150.0, 24)
    np.testing.assert_allclose(f, np.geomspace(5.0, 150.0, 24), rtol=1e-12)


@pytest.mark.parametrize("mode", ["causal", "zerophase"])
def test_bandpass_equals_the_cli(tmp_path, x, mode):
    np.save(tmp_path / "x.npy", x)
    expected = cli_npy(tmp_path, "bandpass", "--input", tmp_path / "x.npy", "--fs", "1000",
                       "--low", "20", "--high", "200", "--order", "4", "--mode", mode)
    got = craft.signals.bandpass(x, fs_hz=1000.0, low_hz=20.0, high_hz=200.0, order=4, mode=mode)
    assert got.dtype == np.float32 and got.shape == x.shape
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)


def test_kde_equals_the_cli(tmp_path):
    positions = np.array([[0, 0], [-5, 0], [5, 0], [0, -5], [0, 5]], dtype=np.float64)
    values = np.array([[1, 2, 3, 4, 5], [0.5, 0, 0, 0, 2]], dtype=np.float32)
    np.save(tmp_path / "p.npy", positions)
    np.save(tmp_path / "v.npy", values)
    expected = cli_npy(tmp_path, "kde", "--positions", tmp_path / "p.npy", "--values",
                       tmp_path / "v.npy", "--grid", "16x24", "--extent", "-8,8,-6,6",
                       "--sigma", "2.5")
    got = craft.signals.kde(positions, values, grid=(16, 24), extent=(-8, 8, -6, 6),
                            sigma_mm=2.5)
    assert got.shape == expected.shape == (2, 16, 24)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)


def cli_error(args):
    r = subprocess.run([CLI, "signal", *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 1, r.stderr
    return r.stderr.strip().split("craft signal ", 1)[1].split(": ", 1)[1]


@pytest.mark.parametrize("settings,cli", [
    (dict(fs_hz=1000.0, fmin_hz=5.0, fmax_hz=500.0, num_scales=8), ["--fmax", "500"]),
    (dict(fs_hz=1000.0, fmin_hz=150.0, fmax_hz=100.0, num_scales=8),
     ["--fmin", "150", "--fmax", "100"]),
    (dict(fs_hz=-1.0, fmin_hz=5.0, fmax_hz=150.0, num_scales=8), ["--fs", "-1"]),
])
def test_cwt_refuses_what_the_cli_refuses(tmp_path, settings, cli):
    np.save(tmp_path / "x.npy", np.zeros(512))
    args = ["cwt", "--input", tmp_path / "x.npy", "--out", tmp_path / "o.npy", "--scales", "8"]
    if "--fs" not in cli:
        args += ["--fs", "1000"]
    expected = cli_error(args + cli)
    with pytest.raises(ValueError) as e:
        craft.signals.cwt(np.zeros(512), **settings)
    assert str(e.value) == "craft.signals.cwt: " + expected
    assert not (tmp_path / "o.npy").exists()


def test_bandpass_refuses_a_band_at_nyquist(tmp_path):
    np.save(tmp_path / "x.npy", np.zeros(512))
    expected = cli_error(["bandpass", "--input", tmp_path / "x.npy", "--out", tmp_path / "o.npy",
                          "--fs", "400", "--low", "20", "--high", "200"])
    with pytest.raises(ValueError) as e:
        craft.signals.bandpass(np.zeros(512), 400.0, 20.0, 200.0)
    assert str(e.value) == "craft.signals.bandpass: " + expected
    assert "Nyquist" in str(e.value)
    with pytest.raises(ValueError, match="mode"):
        craft.signals.bandpass(np.zeros(512), 1000.0, 20.0, 200.0, mode="acausal")


@pytest.mark.parametrize("bad,message", [
    (np.zeros(64, dtype=np.int32), "expected a float32 or float64 array, found int32"),
    (np.zeros(64, dtype=np.complex64), "found complex64"),
    (np.zeros((2, 2, 64)), r"expected \[N\] or \[B, N\], found \[2, 2, 64\]"),
    ("a string", "expected a float32 or float64 array"),
])
def test_bad_arrays_raise_value_error(bad, message):
    with pytest.raises(ValueError, match=message):
        craft.signals.cwt(bad, 1000.0, 5.0, 150.0, 8)


def test_non_finite_input_raises_value_error():
    x = np.zeros((2, 512))
    x[1, 3] = np.nan
    with pytest.raises(ValueError, match="x: expected finite values, found nan at flat index 515"):
        craft.signals.cwt(x, 1000.0, 5.0, 150.0, 8)
    with pytest.raises(ValueError, match="x: expected finite values, found inf"):
        craft.signals.bandpass(np.full(512, np.inf), 1000.0, 20.0, 200.0)
    with pytest.raises(ValueError, match="values: expected finite values"):
        craft.signals.kde(np.zeros((5, 2)), np.array([0, 0, np.nan, 0, 0]))


def test_kde_refuses_mismatched_shapes():
    with pytest.raises(ValueError, match=r"positions_mm: expected \[M, 2\].*found \[5, 3\]"):
        craft.signals.kde(np.zeros((5, 3)), np.zeros(5))
    with pytest.raises(ValueError, match=r"values: expected \[5\] or \[B, 5\].*found \[4\]"):
        craft.signals.kde(np.zeros((5, 2)), np.zeros(4))
    with pytest.raises(ValueError, match="sigma_mm"):
        craft.signals.kde(np.zeros((5, 2)), np.zeros(5), sigma_mm=0.0)


def test_empty_and_too_short_inputs_are_handled():
    assert craft.signals.bandpass(np.zeros((2, 0)), 1000.0, 20.0, 200.0).shape == (2, 0)
    with pytest.raises(ValueError, match=r"^craft.signals.kde: .*M >= 1"):
        craft.signals.kde(np.zeros((0, 2)), np.zeros(0), grid=(4, 6))
    for x in (np.zeros(0), np.zeros((0, 16)), np.zeros(64)):
        with pytest.raises(ValueError, match="^craft.signals.cwt: .*window"):
            craft.signals.cwt(x, 1000.0, 1.0, 150.0, 8)
    with pytest.raises(ValueError, match="^craft.signals.bandpass: "):
        craft.signals.bandpass(np.zeros(8), 1000.0, 20.0, 200.0, mode="zerophase")
