"""gonio.load, gonio.HeightMap, gonio.stats and gonio.synth against the sample files' independent
reference values (tests/data/REFERENCE-VALUES.md) and against themselves (file vs array)."""

import math

import numpy as np
import pytest

import gonio
from conftest import DATA


def close(value, expected, relative):
    return math.isclose(value, expected, rel_tol=relative)


def test_load_gives_heights_in_metres_with_spacing_and_metadata(al3d, al3d_path):
    heights = al3d.heights
    assert isinstance(heights, np.ndarray)
    assert heights.dtype == np.float64
    assert heights.shape == (296, 200) == al3d.shape == (al3d.ny, al3d.nx)
    assert close(al3d.dx, 0.438027e-6, 1e-5) and close(al3d.dy, 0.438027e-6, 1e-5)
    assert al3d.file == str(al3d_path)
    assert al3d.metadata["format"] == "AL3D"
    assert al3d.metadata["synthetic"] is False
    # Heights in metres: a few micrometres from lowest to highest.
    assert 1e-6 < np.nanmax(heights) - np.nanmin(heights) < 1e-4


def test_stats_match_the_reference_values(al3d):
    levelled = gonio.stats(al3d)
    assert levelled["levelling"] == "plane"
    assert (levelled["nx"], levelled["ny"]) == (200, 296)
    assert close(levelled["sa_m"], 0.230196e-6, 1e-4)
    assert close(levelled["sq_m"], 0.289822e-6, 1e-4)
    assert close(levelled["sku"], 3.07128, 1e-4)
    assert close(levelled["sdq"], 0.089687, 1e-4)
    assert close(levelled["lc_x_m"], 6.32577e-6, 1e-4)
    assert close(levelled["lc_y_m"], 7.47105e-6, 1e-4)
    raw = gonio.stats(al3d, level="none")
    assert raw["levelling"] == "none"
    assert close(raw["sq_m"], 7.68827e-6, 1e-5)


def test_stats_of_a_path_equal_stats_of_the_map(al3d, al3d_path):
    assert gonio.stats(al3d_path) == gonio.stats(al3d)
    assert gonio.stats(str(al3d_path)) == gonio.stats(al3d)


def test_stats_of_the_array_equal_stats_of_the_file(al3d):
    from_file = gonio.stats(al3d)
    from_array = gonio.stats(al3d.heights, al3d.dx, al3d.dy)
    for key, value in from_file.items():
        if key in ("file", "format", "instrument"):
            continue
        assert from_array[key] == value, key
    assert from_array["file"] is None
    # A HeightMap built from the array gives the same again.
    rebuilt = gonio.HeightMap(al3d.heights, al3d.dx, al3d.dy)
    assert gonio.stats(rebuilt)["sq_m"] == from_file["sq_m"]


def test_arrays_of_any_layout_and_type_are_read_as_rows_along_y(al3d):
    transposed = np.asarray(al3d.heights).T  # not C-contiguous
    report = gonio.stats(transposed, al3d.dx)
    assert (report["nx"], report["ny"]) == (296, 200)
    assert gonio.HeightMap(transposed, al3d.dx).heights.tolist() == transposed.tolist()
    as_float32 = gonio.HeightMap(np.ones((3, 4), dtype=np.float32) * 1e-6, 1e-6, 2e-6)
    assert as_float32.shape == (3, 4) and as_float32.dy == 2e-6
    assert gonio.HeightMap([[0.0, 1e-6], [2e-6, 3e-6]], 1e-6).heights[1, 0] == 2e-6


def test_unmeasured_points_are_nan():
    # Wyko OPD sample: 0.9996 of its points measured (REFERENCE-VALUES.md).
    opd = gonio.load(DATA / "instruments" / "opd-1.opd")
    heights = opd.heights
    missing = int(np.isnan(heights).sum())
    assert missing > 0
    assert close(opd.valid_fraction, 0.999622, 1e-5)
    assert missing == round((1 - opd.valid_fraction) * heights.size)
    report = gonio.stats(opd)
    assert close(report["sq_m"], 6.7112e-9, 1e-4)
    # NaN in an array given back in are unmeasured points again.
    assert gonio.stats(heights, opd.dx, opd.dy)["valid_fraction"] == opd.valid_fraction
    with_inf = np.where(np.isnan(heights), np.inf, heights)
    assert gonio.HeightMap(with_inf, opd.dx).valid_fraction == opd.valid_fraction


def test_channels_of_a_multi_channel_file():
    path = DATA / "instruments" / "di-3.di"
    listed = gonio.channels(path)
    names = [channel["name"] for channel in listed]
    assert names[0] == "ZSensor" and "Height" in names
    by_index = gonio.load(path, channel=names.index("Height"))
    by_name = gonio.load(path, channel="Height")
    assert by_index.metadata["channel"] == by_name.metadata["channel"] == "Height"
    assert gonio.load(path).metadata["channel"] == "ZSensor"
    assert gonio.stats(path, channel="Height")["channel"] == "Height"
    with pytest.raises(ValueError, match="no channel"):
        gonio.load(path, channel="Nonexistent")


def test_synth_gives_the_asked_surface():
    gaussian = gonio.synth("gaussian", nx=128, ny=64, dx_um=0.5, sq_um=0.2, seed=7)
    assert gaussian.shape == (64, 128)
    assert gaussian.dx == 0.5e-6
    assert gaussian.metadata["synthetic"] is True
    assert close(gonio.stats(gaussian, level="none")["sq_m"], 0.2e-6, 1e-9)
    again = gonio.synth("gaussian", nx=128, ny=64, dx_um=0.5, sq_um=0.2, seed=7)
    other = gonio.synth("gaussian", nx=128, ny=64, dx_um=0.5, sq_um=0.2, seed=8)
    assert np.array_equal(gaussian.heights, again.heights)
    assert not np.array_equal(gaussian.heights, other.heights)
    assert np.all(gonio.synth("flat", nx=8, ny=8).heights == 0.0)
    plane = gonio.synth("plane", nx=8, ny=4, slope_x=0.02)
    assert close(plane.heights[0, 1] - plane.heights[0, 0], 0.02 * 0.25e-6, 1e-9)


def test_synth_paper_grade_at_an_objective():
    paper = gonio.synth("paper", grade="JET+", magnification="x50", nx=256, ny=128)
    assert paper.shape == (128, 256)
    assert "synthetic" in paper.metadata["title"]
    assert gonio.stats(paper)["sq_m"] > 0


@pytest.mark.parametrize(
    "call, error",
    [
        (lambda: gonio.load(DATA / "missing.x3p"), FileNotFoundError),
        (lambda: gonio.load(DATA / "SOURCES.md"), ValueError),
        (lambda: gonio.stats(np.zeros(5), 1e-6), ValueError),
        (lambda: gonio.stats(np.zeros((2, 3, 4)), 1e-6), ValueError),
        (lambda: gonio.stats(np.zeros((0, 3)), 1e-6), ValueError),
        (lambda: gonio.stats(np.zeros((4, 4))), ValueError),
        (lambda: gonio.stats(np.zeros((4, 4)), float("nan")), ValueError),
        (lambda: gonio.stats(np.zeros((4, 4)), 1e-6, -1e-6), ValueError),
        (lambda: gonio.stats(np.zeros((4, 4)), float("inf")), ValueError),
        (lambda: gonio.stats(np.full((4, 4), 1e9), 1e-6), ValueError),
        (lambda: gonio.stats(np.full((4, 4), np.nan), 1e-6), ValueError),
        (lambda: gonio.stats(np.zeros((4, 4)), 1e-6, level="tilted"), ValueError),
        (lambda: gonio.stats(np.zeros((4, 4)), 1e-6, channel=1), ValueError),
        (lambda: gonio.stats(gonio.synth("flat", nx=4, ny=4), 1e-6), ValueError),
        (lambda: gonio.stats(DATA / "al3d" / "al3d-1.al3d", 1e-6), ValueError),
        (lambda: gonio.synth("wavy"), ValueError),
        (lambda: gonio.synth("flat", nx=0), ValueError),
        (lambda: gonio.synth("gaussian", nx=16, ny=16, sq_um=-1), ValueError),
        (lambda: gonio.synth("paper", grade="newsprint"), ValueError),
        (lambda: gonio.synth("paper", magnification="x7"), ValueError),
    ],
)
def test_bad_input_raises_with_the_engines_message(call, error):
    with pytest.raises(error) as raised:
        call()
    assert str(raised.value)
