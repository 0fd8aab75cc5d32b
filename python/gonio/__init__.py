"""gonio from Python: height maps, ISO 25178 roughness and the virtual goniometer.

The functions mirror the ``gonio`` command line and give the numbers its ``--json`` prints for
the same inputs:

- :func:`load` reads a height map file into a :class:`HeightMap` (heights as a NumPy array in
  metres, NaN where unmeasured, with ``dx``, ``dy`` and ``metadata``);
- :func:`stats` gives the roughness report of ``gonio stats --json`` as a dict;
- :func:`trace` runs the goniometer of ``gonio trace --json`` and gives its report as a dict, with
  the indicatrix as NumPy arrays;
- :func:`synth` makes the synthetic surfaces of ``gonio synth``.

Every function that takes a map takes a :class:`HeightMap`, a path, or a 2-D array of heights in
metres with its spacing ``dx`` (and ``dy``, default ``dx``) in metres. Lengths given to the
functions carry their unit in their name (``dx_um``, ``lamp_radius_um``); angles are in degrees.
Bad input raises ``ValueError`` (``OSError`` for a file that cannot be read) with the engine's
message.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _gonio
from ._gonio import HeightMap, __version__

__all__ = ["HeightMap", "load", "channels", "stats", "trace", "synth", "__version__"]

PathLike = Union[str, "os.PathLike[str]"]
MapSource = Union[HeightMap, PathLike, np.ndarray, Sequence[Sequence[float]]]
Spacing = Union[float, Tuple[float, float]]


def _spacing_pair(spacing_um: Optional[Spacing]) -> Optional[Tuple[float, float]]:
    if spacing_um is None:
        return None
    if isinstance(spacing_um, (int, float)):
        return (float(spacing_um), float(spacing_um))
    dx, dy = spacing_um
    return (float(dx), float(dy))


def _channel_text(channel: Optional[Union[int, str]]) -> Optional[str]:
    return None if channel is None else str(channel)


def load(
    path: PathLike,
    channel: Optional[Union[int, str]] = None,
    *,
    spacing_um: Optional[Spacing] = None,
    z_scale: Optional[float] = None,
) -> HeightMap:
    """Reads a height map file of any format gonio knows (X3P, AL3D, SUR, GWY, SDF, ...).

    ``channel`` picks a channel of a multi-channel file by index or name (default: the first
    topography channel; see :func:`channels`). ``spacing_um`` (DX or (DX, DY), µm) and ``z_scale``
    (metres per height unit) are for files that store none, as ``--spacing-um`` and ``--z-scale``.
    """
    return _gonio.load(
        os.fspath(path), _channel_text(channel), _spacing_pair(spacing_um), z_scale
    )


def channels(
    path: PathLike,
    *,
    spacing_um: Optional[Spacing] = None,
    z_scale: Optional[float] = None,
) -> List[Dict[str, Any]]:
    """The channels of a file (``index``, ``name``, ``unit``, ``topography``...), as
    ``gonio stats FILE --list-channels --json`` lists them."""
    return json.loads(_gonio.channels(os.fspath(path), _spacing_pair(spacing_um), z_scale))


def _as_map(
    source: MapSource,
    dx: Optional[float],
    dy: Optional[float],
    channel: Optional[Union[int, str]],
) -> HeightMap:
    """The map a function was given: a HeightMap as it is, a path loaded, an array wrapped."""
    if isinstance(source, (str, os.PathLike)):
        if dx is not None or dy is not None:
            raise ValueError("dx and dy are for an array of heights, not for a file")
        return load(source, channel)
    if channel is not None:
        raise ValueError("channel is for a file, not for a map or an array")
    if isinstance(source, HeightMap):
        if dx is not None or dy is not None:
            raise ValueError("dx and dy are for an array of heights, not for a HeightMap")
        return source
    if dx is None:
        raise ValueError("an array of heights needs its spacing: dx (and dy), in metres")
    return HeightMap(source, dx, dy)


def stats(
    source: MapSource,
    dx: Optional[float] = None,
    dy: Optional[float] = None,
    *,
    level: str = "plane",
    channel: Optional[Union[int, str]] = None,
) -> Dict[str, Any]:
    """The ISO 25178 parameters of a map after levelling (``"plane"`` or ``"none"``).

    The dict has the keys and values of ``gonio stats --json``: ``nx``, ``ny``, ``dx_m``,
    ``dy_m``, ``valid_fraction``, ``sa_m``, ``sq_m``, ``ssk``, ``sku``, ``sp_m``, ``sv_m``,
    ``sz_m``, ``sdq``, ``sdr_percent``, ``lc_x_m``, ``lc_y_m``, ``lc_min_m``, ``lc_max_m``,
    ``sal_m``, ``str``, the file's metadata and ``warnings``; ``file`` is None for a map not read
    from a file.
    """
    return json.loads(_gonio.stats(_as_map(source, dx, dy, channel), level))


def _pairs(values: List[List[float]]) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).reshape(-1, 2)


def trace(
    source: MapSource,
    dx: Optional[float] = None,
    dy: Optional[float] = None,
    *,
    theta: float = 75.0,
    phi: float = 0.0,
    rays: int = 50_000,
    aperture_deg: float = 2.0,
    n: float = 1.5,
    k: float = 0.0,
    max_bounces: int = 100,
    seed: int = 1,
    model: str = "trace",
    precision: float = 0.01,
    wavelength_nm: float = 550.0,
    max_rays: int = 16_000_000,
    lamp_radius_um: Optional[float] = None,
    lamp_distance_um: float = 1000.0,
    lamp_spread_deg: float = 0.0,
    receptor_radius_um: Optional[float] = None,
    receptor_distance_um: float = 1000.0,
    polarisation: str = "unpolarised",
    mirror: bool = False,
    diffuse_albedo: float = 0.0,
    edges: str = "clip",
    jitter: bool = False,
    threads: Optional[int] = None,
    level: str = "plane",
    channel: Optional[Union[int, str]] = None,
) -> Dict[str, Any]:
    """Ray traces the virtual goniometer on a map, with the options and defaults of
    ``gonio trace`` (the lamp at polar angle ``theta`` and azimuth ``phi``, degrees; its radius by
    default a third of the map's smaller side, so the spot fits; ``model`` one of ``"trace"``,
    ``"auto"``, ``"facet"``, ``"fresnel"``; ``edges`` ``"clip"`` or ``"periodic"``;
    ``polarisation`` ``"unpolarised"``, ``"s"`` or ``"p"``). The map is levelled first
    (``level``), as the command line does.

    The dict has the keys of ``gonio trace --json`` (``gloss``, ``gloss_standard_error``,
    ``gloss_units``, ``reflectance``, ``lost_side``, ``trapped``, ``through_holes``, ``absorbed``,
    ``diffuse``, ``model_used``, ``warnings``...), except that the indicatrix comes as NumPy arrays:
    ``view_angles_deg`` (t, degrees), ``indicatrix`` (I(t)) and ``single_scatter_indicatrix``
    (its single-bounce part, empty when an analytic model answered); ``bounce_fractions`` and
    ``bounce_histogram`` are arrays too. The GIL is released while it traces.
    """
    report = json.loads(
        _gonio.trace(
            _as_map(source, dx, dy, channel),
            theta=theta,
            phi=phi,
            rays=rays,
            aperture_deg=aperture_deg,
            n=n,
            k=k,
            max_bounces=max_bounces,
            seed=seed,
            model=model,
            precision=precision,
            wavelength_nm=wavelength_nm,
            max_rays=max_rays,
            lamp_radius_um=lamp_radius_um,
            lamp_distance_um=lamp_distance_um,
            lamp_spread_deg=lamp_spread_deg,
            receptor_radius_um=receptor_radius_um,
            receptor_distance_um=receptor_distance_um,
            polarisation=polarisation,
            mirror=mirror,
            diffuse_albedo=diffuse_albedo,
            edges=edges,
            jitter=jitter,
            threads=threads,
            level=level,
        )
    )
    indicatrix = _pairs(report["indicatrix"])
    report["view_angles_deg"] = indicatrix[:, 0].copy()
    report["indicatrix"] = indicatrix[:, 1].copy()
    report["single_scatter_indicatrix"] = _pairs(report["single_scatter_indicatrix"])[:, 1].copy()
    report["bounce_fractions"] = np.asarray(report["bounce_fractions"], dtype=np.float64)
    report["bounce_histogram"] = np.asarray(report["bounce_histogram"], dtype=np.uint64)
    return report


def synth(
    kind: str,
    *,
    nx: Optional[int] = None,
    ny: Optional[int] = None,
    dx_um: Optional[float] = None,
    sq_um: float = 0.1,
    lc_um: float = 2.0,
    lc_y_um: Optional[float] = None,
    seed: int = 1,
    amplitude_um: float = 0.5,
    wavelength_um: float = 20.0,
    direction_deg: float = 0.0,
    slope_x: float = 0.01,
    slope_y: float = 0.0,
    hurst: float = 0.8,
    rolloff_um: float = 50.0,
    grade: str = "JET+",
    magnification: str = "x50",
) -> HeightMap:
    """A synthetic surface, with the options and defaults of ``gonio synth``: ``kind`` one of
    ``"flat"``, ``"plane"`` (``slope_x``, ``slope_y``), ``"sine"`` (``amplitude_um``,
    ``wavelength_um``, ``direction_deg``), ``"gaussian"`` and ``"exponential"`` (``sq_um``,
    ``lc_um``, ``lc_y_um``, ``seed``), ``"fractal"`` (``sq_um``, ``hurst``, ``rolloff_um``,
    ``seed``), or ``"paper"``: one of the paper's grades (``"Q-"``, ``"Q+"``, ``"C"``, ``"JET-"``,
    ``"JET+"``) as an objective (``"x5"`` to ``"x100"``) sees it. 512 x 512 points at 0.25 µm
    unless given (the paper: its 1280 x 1024 image at the objective's spacing). The same seed
    gives the same map.
    """
    return _gonio.synth(
        kind,
        nx=nx,
        ny=ny,
        dx_um=dx_um,
        sq_um=sq_um,
        lc_um=lc_um,
        lc_y_um=lc_y_um,
        seed=seed,
        amplitude_um=amplitude_um,
        wavelength_um=wavelength_um,
        direction_deg=direction_deg,
        slope_x=slope_x,
        slope_y=slope_y,
        hurst=hurst,
        rolloff_um=rolloff_um,
        grade=grade,
        magnification=magnification,
    )
