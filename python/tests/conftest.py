"""Shared fixtures: the repository's sample files and a small rough map."""

from pathlib import Path

import pytest

import gonio

REPOSITORY = Path(__file__).resolve().parents[2]
DATA = REPOSITORY / "tests" / "data"


@pytest.fixture(scope="session")
def al3d_path() -> Path:
    """Alicona AL3D sample: 200 x 296 points at 0.438027 µm (tests/data/REFERENCE-VALUES.md)."""
    return DATA / "al3d" / "al3d-1.al3d"


@pytest.fixture(scope="session")
def al3d(al3d_path):
    return gonio.load(al3d_path)


@pytest.fixture(scope="session")
def rough():
    """A Gaussian surface rough enough for multiple bounces, small enough to trace quickly."""
    return gonio.synth("gaussian", nx=128, ny=128, dx_um=0.25, sq_um=0.3, lc_um=1.0, seed=3)
