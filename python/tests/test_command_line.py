"""Python against the command line: the same numbers as `gonio stats --json` and
`gonio trace --json` for the same file. Runs where a `gonio` binary is at hand (the one
`cargo test` builds under target/, or $GONIO_BIN, built from the same source); skipped
elsewhere."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import gonio
from conftest import REPOSITORY


def gonio_binary():
    """$GONIO_BIN, else the newest of the repository's builds, else `gonio` on the PATH."""
    if os.environ.get("GONIO_BIN"):
        return os.environ["GONIO_BIN"]
    built = [REPOSITORY / "target" / profile / "gonio" for profile in ("release", "debug")]
    built = [path for path in built if path.is_file() and os.access(path, os.X_OK)]
    if built:
        return str(max(built, key=lambda path: path.stat().st_mtime))
    return shutil.which("gonio")


BINARY = gonio_binary()
pytestmark = pytest.mark.skipif(BINARY is None, reason="no gonio binary (run cargo build first)")

# Timings differ between any two runs.
TIMINGS = ("build_s", "elapsed_s", "rays_per_second")


def command_line(*arguments):
    output = subprocess.run([BINARY, *arguments, "--json"], check=True, capture_output=True, text=True)
    return json.loads(output.stdout)


def test_stats_equal_the_command_line(al3d_path):
    for level in ("plane", "none"):
        assert gonio.stats(al3d_path, level=level) == command_line("stats", str(al3d_path), "--level", level)


def test_trace_equals_the_command_line(al3d_path):
    options = ["--rays", "20000", "--theta", "60", "--seed", "3", "--jitter"]
    expected = command_line("trace", str(al3d_path), *options)
    report = gonio.trace(al3d_path, rays=20_000, theta=60, seed=3, jitter=True)
    pairs = np.column_stack([report.pop("view_angles_deg"), report.pop("indicatrix")])
    assert pairs.tolist() == expected.pop("indicatrix")
    single = report.pop("single_scatter_indicatrix")
    assert single.tolist() == [value for _, value in expected.pop("single_scatter_indicatrix")]
    for key in TIMINGS:
        report.pop(key)
        expected.pop(key)
    report["bounce_fractions"] = report["bounce_fractions"].tolist()
    report["bounce_histogram"] = report["bounce_histogram"].tolist()
    assert report == expected
