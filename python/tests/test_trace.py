"""gonio.trace against closed forms (Fresnel on a flat surface), the energy accounting, its
determinism, and its refusals."""

import math

import numpy as np
import pytest

import gonio

ENERGY_FIELDS = ("reflectance", "lost_side", "trapped", "through_holes", "absorbed")


def fresnel_unpolarised(theta_deg, n):
    """Reflectance of a smooth dielectric of index n for unpolarised light (the mean of s and p)."""
    cos_i = math.cos(math.radians(theta_deg))
    sin_t = math.sin(math.radians(theta_deg)) / n
    cos_t = math.sqrt(1 - sin_t**2)
    r_s = (cos_i - n * cos_t) / (cos_i + n * cos_t)
    r_p = (n * cos_i - cos_t) / (n * cos_i + cos_t)
    return (r_s**2 + r_p**2) / 2


FLAT = np.zeros((64, 64))


@pytest.mark.parametrize("theta, n", [(75.0, 1.5), (60.0, 1.5), (20.0, 1.6)])
def test_flat_surface_reflects_the_fresnel_reflectance_into_the_gloss(theta, n):
    report = gonio.trace(FLAT, 1e-6, theta=theta, n=n, rays=4000)
    expected = fresnel_unpolarised(theta, n)
    assert math.isclose(report["gloss"], expected, rel_tol=1e-9)
    assert math.isclose(report["reflectance"], expected, rel_tol=1e-9)
    assert math.isclose(report["absorbed"], 1 - expected, rel_tol=1e-9)
    assert report["model_used"] == "trace"
    assert report["rays"] == 4000
    assert math.isclose(report["theta_deg"], theta, rel_tol=1e-12)


def test_indicatrix_comes_as_arrays_with_the_gloss_at_the_specular_angle():
    report = gonio.trace(FLAT, 1e-6, rays=4000)
    angles, indicatrix = report["view_angles_deg"], report["indicatrix"]
    assert isinstance(angles, np.ndarray) and isinstance(indicatrix, np.ndarray)
    assert angles.shape == indicatrix.shape == report["single_scatter_indicatrix"].shape
    specular = int(np.argmin(np.abs(angles - 75.0)))
    assert angles[specular] == 75.0
    assert indicatrix[specular] == report["gloss"]
    # A mirror-flat surface sends nothing far from the specular direction.
    assert np.all(indicatrix[np.abs(angles - 75.0) > 3.0] == 0.0)
    assert report["bounce_histogram"].sum() == 4000


def test_energy_is_conserved_on_a_rough_surface(rough):
    report = gonio.trace(rough, rays=20_000, max_bounces=2)
    assert report["trapped"] > 0 and report["lost_side"] >= 0
    total = sum(report[field] for field in ENERGY_FIELDS)
    assert math.isclose(total, 1.0, abs_tol=1e-9)
    assert 0 < report["gloss"] < report["reflectance"] < 1
    assert report["gloss_standard_error"] > 0
    assert len(report["bounce_fractions"]) == 2


def test_same_seed_gives_the_same_numbers(rough):
    first = gonio.trace(rough, rays=20_000, seed=5, jitter=True)
    again = gonio.trace(rough, rays=20_000, seed=5, jitter=True, threads=1)
    other = gonio.trace(rough, rays=20_000, seed=6, jitter=True)
    assert first["gloss"] == again["gloss"]
    assert np.array_equal(first["indicatrix"], again["indicatrix"])
    assert first["gloss"] != other["gloss"]


def test_map_array_and_path_give_the_same_trace(al3d, al3d_path):
    of_map = gonio.trace(al3d, rays=10_000)
    of_path = gonio.trace(al3d_path, rays=10_000)
    of_array = gonio.trace(al3d.heights, al3d.dx, al3d.dy, rays=10_000)
    assert of_map["gloss"] == of_path["gloss"] == of_array["gloss"]
    assert np.array_equal(of_map["indicatrix"], of_array["indicatrix"])
    # The lamp's default radius lets its spot fit the map: a third of the smaller side, times cos θ.
    smaller_side = min(al3d.nx * al3d.dx, al3d.ny * al3d.dy)
    assert of_map["lamp_radius_m"] < smaller_side / 3


def test_analytic_models_answer_without_rays(rough):
    fresnel = gonio.trace(FLAT, 1e-6, model="fresnel")
    assert fresnel["model_used"] == "fresnel" and fresnel["rays"] == 0
    assert math.isclose(fresnel["gloss"], fresnel_unpolarised(75.0, 1.5), rel_tol=1e-9)
    assert fresnel["reflectance"] is None
    assert fresnel["single_scatter_indicatrix"].size == 0
    auto = gonio.trace(rough, model="auto", precision=0.2, max_rays=200_000)
    assert auto["model_used"] in ("trace", "facet", "fresnel", "coherent_plus_trace")
    assert auto["model_reason"]


@pytest.mark.parametrize(
    "options",
    [
        {"rays": 0},
        {"rays": -5},
        {"rays": 10**12},
        {"theta": 95.0},
        {"theta": float("nan")},
        {"n": float("nan")},
        {"aperture_deg": -1.0},
        {"max_bounces": 0},
        {"threads": 0},
        {"model": "wave"},
        {"edges": "mirrored"},
        {"polarisation": "circular"},
        {"level": "tilted"},
        {"lamp_radius_um": -3.0},
        {"precision": 0.0},
    ],
)
def test_bad_options_raise_value_error(options):
    with pytest.raises(ValueError) as raised:
        gonio.trace(FLAT, 1e-6, **options)
    assert str(raised.value)


def test_a_map_with_no_measured_point_is_refused():
    with pytest.raises(ValueError, match="valid points"):
        gonio.trace(np.full((8, 8), np.nan), 1e-6)


def test_tracing_releases_the_gil(rough):
    """Python threads keep running while a trace runs: the main thread's longest pause stays far
    below the trace's duration (it would last the whole trace with the GIL held)."""
    import threading
    import time

    timings = {}

    def work():
        started = time.perf_counter()
        gonio.trace(rough, rays=1_000_000, threads=1)
        timings["trace_s"] = time.perf_counter() - started

    worker = threading.Thread(target=work)
    last = time.perf_counter()
    longest_pause = 0.0
    worker.start()
    while worker.is_alive():
        now = time.perf_counter()
        longest_pause = max(longest_pause, now - last)
        last = now
        time.sleep(0.001)
    worker.join()
    assert timings["trace_s"] > 0.05, "the trace is too short to tell"
    assert longest_pause < timings["trace_s"] / 3
