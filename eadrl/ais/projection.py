"""WGS 84 latitude/longitude to a local metric NED frame through a UTM projection (pyproj).

The UTM zone is chosen from the data (``pyproj.database.query_utm_crs_info`` on the positions' centre; EPSG:32648,
WGS 84 / UTM zone 48N, for Singapore). Transformers are built with ``always_xy=True``, so coordinates are
(lon, lat) in and (easting, northing) out — without it EPSG:4326 is (lat, lon) and the axes silently swap
(project reference §14). The local frame subtracts an origin: ``x`` = northing - northing0 (north),
``y`` = easting - easting0 (east), in metres.

Headings: grid north differs from true north by the grid convergence (-0.023 deg at the Eastern Boarding
Ground, below the 0.1 deg resolution of AIS COG), and :class:`LocalFrame` converts true headings to grid headings
with the convergence at its origin. The UTM point scale factor (0.99977 there, 2.3 m per 10 km) is not undone:
distances are grid distances.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pyproj import CRS, Proj, Transformer
from pyproj.aoi import AreaOfInterest
from pyproj.database import query_utm_crs_info

#: how far positions may lie outside a projected CRS's area of use [deg] before :func:`crs_misfit` objects
AREA_MARGIN_DEG = 1.0
#: the largest point scale error of a projection over the data (1 %: 10 m per km) before :func:`crs_misfit` objects
MAX_SCALE_ERROR = 0.01


def _finite_positions(lat_deg: ArrayLike, lon_deg: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    lat = np.asarray(lat_deg, dtype=np.float64).ravel()
    lon = np.asarray(lon_deg, dtype=np.float64).ravel()
    finite = np.isfinite(lat) & np.isfinite(lon)
    return lat[finite], lon[finite]


def crs_misfit(crs: str | CRS, lat_deg: ArrayLike, lon_deg: ArrayLike) -> str | None:
    """Why a projected CRS does not suit WGS 84 positions, in words, or None when it does.

    It does not when the positions lie over :data:`AREA_MARGIN_DEG` outside its area of use, or where its point
    scale differs from 1 by over :data:`MAX_SCALE_ERROR` (distances in the frame are then off by as much; UTM 10N at
    Singapore: scale 1.47).

    :param crs: the projected CRS
    :param lat_deg: latitudes [deg] (NaNs ignored)
    :param lon_deg: longitudes [deg]
    """
    crs = CRS.from_user_input(crs)
    lat, lon = _finite_positions(lat_deg, lon_deg)
    if not lat.size:
        return None
    south, north, west, east = lat.min(), lat.max(), lon.min(), lon.max()
    area = crs.area_of_use
    outside = area is not None and (
        west < area.west - AREA_MARGIN_DEG
        or east > area.east + AREA_MARGIN_DEG
        or south < area.south - AREA_MARGIN_DEG
        or north > area.north + AREA_MARGIN_DEG
    )
    corners_lon = np.array([west, west, east, east, 0.5 * (west + east)])
    corners_lat = np.array([south, north, south, north, 0.5 * (south + north)])
    factors = Proj(crs).get_factors(corners_lon, corners_lat)
    scales = np.concatenate([np.atleast_1d(factors.meridional_scale), np.atleast_1d(factors.parallel_scale)])
    worst = float(scales[np.argmax(np.abs(scales - 1.0))]) if np.isfinite(scales).all() else math.nan
    if not outside and abs(worst - 1.0) <= MAX_SCALE_ERROR:  # False for NaN
        return None
    data = f"the data (lat {south:.4f}..{north:.4f}, lon {west:.4f}..{east:.4f} deg)"
    parts = [f"{crs.to_string()} ({crs.name}): "]
    if outside and area is not None:
        bounds = f"lat {area.south:g}..{area.north:g}, lon {area.west:g}..{area.east:g} deg"
        parts.append(f"{data} lie outside its area of use ({bounds}); its point scale there ")
    else:
        parts.append(f"its point scale at {data} ")
    if math.isnan(worst):
        parts.append("is not defined")
    else:
        longer = "longer" if worst > 1.0 else "shorter"
        parts.append(f"is {worst:.4f}: distances {100.0 * abs(worst - 1.0):.3g} % {longer} than on the ground")
    try:
        parts.append(f"; crs: auto would take {utm_crs_for(lat, lon).to_string()}")
    except ValueError:
        pass
    return "".join(parts)


def utm_crs_for(lat_deg: ArrayLike, lon_deg: ArrayLike) -> CRS:
    """The WGS 84 UTM CRS of the zone holding the centre of the given positions (NaNs ignored).

    :param lat_deg: latitudes [deg]
    :param lon_deg: longitudes [deg]
    :return: e.g. ``CRS("EPSG:32648")`` near Singapore
    :raises ValueError: no finite position, or positions outside [-90, 90] x [-180, 180]
    """
    lat, lon = _finite_positions(lat_deg, lon_deg)
    if not lat.size:
        raise ValueError("utm_crs_for: expected at least one finite (lat, lon) position")
    if np.any(np.abs(lat) > 90.0) or np.any(np.abs(lon) > 180.0):
        raise ValueError("utm_crs_for: expected latitudes in [-90, 90] and longitudes in [-180, 180] [deg]")
    centre_lat = 0.5 * (lat.min() + lat.max())
    centre_lon = 0.5 * (lon.min() + lon.max())
    infos = query_utm_crs_info(
        datum_name="WGS 84",
        area_of_interest=AreaOfInterest(centre_lon, centre_lat, centre_lon, centre_lat),
    )
    # The centre on a zone boundary matches two zones; take the lower code (deterministic).
    codes = sorted(f"{info.auth_name}:{info.code}" for info in infos if info.auth_name == "EPSG")
    if not codes:
        raise ValueError(f"utm_crs_for: no WGS 84 UTM zone found for ({centre_lat:.5f}, {centre_lon:.5f})")
    return CRS.from_user_input(codes[0])


class LocalFrame:
    """A local NED frame [m] about an origin, on a UTM grid.

    :param origin_lat_deg: origin latitude [deg]
    :param origin_lon_deg: origin longitude [deg]
    :param crs: the projected CRS (``"EPSG:32648"``, a :class:`pyproj.CRS`), or None for the UTM zone of the origin
    """

    def __init__(self, origin_lat_deg: float, origin_lon_deg: float, crs: str | CRS | None = None) -> None:
        if not (math.isfinite(origin_lat_deg) and abs(origin_lat_deg) <= 90.0):
            raise ValueError(f"LocalFrame origin_lat_deg: expected a latitude in [-90, 90] [deg], got {origin_lat_deg}")
        if not (math.isfinite(origin_lon_deg) and abs(origin_lon_deg) <= 180.0):
            raise ValueError(f"LocalFrame origin_lon_deg: expected a longitude in [-180, 180] [deg], got {origin_lon_deg}")
        self.crs = utm_crs_for(origin_lat_deg, origin_lon_deg) if crs is None else CRS.from_user_input(crs)
        if not self.crs.is_projected:
            raise ValueError(f"LocalFrame crs: expected a projected CRS in metres, got {self.crs.to_string()}")
        self.origin_lat_deg = float(origin_lat_deg)
        self.origin_lon_deg = float(origin_lon_deg)
        self._forward = Transformer.from_crs("EPSG:4326", self.crs, always_xy=True)
        self._inverse = Transformer.from_crs(self.crs, "EPSG:4326", always_xy=True)
        easting, northing = self._forward.transform(origin_lon_deg, origin_lat_deg)
        self.origin_easting_m = float(easting)
        self.origin_northing_m = float(northing)
        # Grid bearing of true north at the origin: the image of a 0.001 deg step north.
        east_n, north_n = self._forward.transform(origin_lon_deg, origin_lat_deg + 1e-3)
        self.true_north_grid_bearing_rad = math.atan2(east_n - easting, north_n - northing)

    def warn_if_misfit(self, lat_deg: ArrayLike, lon_deg: ArrayLike, source: str = "LocalFrame") -> None:
        """Warn (one line, starting with ``source``) when the frame's CRS does not suit the data (:func:`crs_misfit`).

        :param lat_deg: latitudes of the data [deg]
        :param lon_deg: longitudes of the data [deg]
        :param source: what chose the CRS, e.g. ``"scene.yaml: crs"``
        """
        problem = crs_misfit(self.crs, lat_deg, lon_deg)
        if problem is not None:
            warnings.warn(f"{source}: {problem}", stacklevel=2)

    def __repr__(self) -> str:
        return f"LocalFrame(origin=({self.origin_lat_deg:.6f}, {self.origin_lon_deg:.6f}), crs={self.crs.to_string()!r})"

    def project(self, lat_deg: ArrayLike, lon_deg: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(easting, northing) on the grid [m]."""
        easting, northing = self._forward.transform(np.asarray(lon_deg, np.float64), np.asarray(lat_deg, np.float64))
        return np.asarray(easting, np.float64), np.asarray(northing, np.float64)

    def to_ned(self, lat_deg: ArrayLike, lon_deg: ArrayLike) -> NDArray[np.float64]:
        """(..., 2) local (north, east) positions [m] of WGS 84 positions [deg]."""
        easting, northing = self.project(lat_deg, lon_deg)
        return np.stack((northing - self.origin_northing_m, easting - self.origin_easting_m), axis=-1)

    def to_latlon(self, position_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lat, lon) [deg] of (..., 2) local (north, east) positions [m]."""
        position = np.asarray(position_m, dtype=np.float64)
        lon, lat = self._inverse.transform(position[..., 1] + self.origin_easting_m, position[..., 0] + self.origin_northing_m)
        return np.asarray(lat, np.float64), np.asarray(lon, np.float64)

    def true_to_grid_rad(self, heading_rad: ArrayLike) -> NDArray[np.float64]:
        """Grid headings of true headings [rad] (not wrapped)."""
        return np.asarray(heading_rad, dtype=np.float64) + self.true_north_grid_bearing_rad

    def grid_to_true_rad(self, heading_rad: ArrayLike) -> NDArray[np.float64]:
        """True headings of grid headings [rad] (not wrapped)."""
        return np.asarray(heading_rad, dtype=np.float64) - self.true_north_grid_bearing_rad
