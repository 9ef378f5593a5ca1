"""Latitude/longitude → local metres, for GPS ground truth.

The azimuthal equidistant projection about an origin (φ0, λ0) on a sphere of
radius R = 6 371 008.8 m (the IUGG mean radius):

    c = 2 asin √(sin²(Δφ/2) + cos φ0 cos φ sin²(Δλ/2))     (great-circle angle)
    α = atan2(sin Δλ cos φ, cos φ0 sin φ − sin φ0 cos φ cos Δλ)   (azimuth)
    x = R c sin α  (east),   y = R c cos α  (north)

keeps every distance *from the origin* exact on the sphere; distances between two
other points are off by under 0.1 % at 400 km (the Nordland line), and headings
by the meridian convergence (≈ Δλ sin φ, a few degrees at the far end), so
compare compass courses with projected tracks only near the origin. The sphere
differs from the WGS-84 ellipsoid by up to 0.3 % in scale; the same projection
is used for every season, so cross-season distances are consistent.
"""
from __future__ import annotations

import numpy as np

EARTH_RADIUS = 6371008.8


def latlon_to_local(lat_deg, lon_deg, origin_deg) -> np.ndarray:
    """``(n, 2)`` east/north metres of points ``lat, lon`` (degrees) about ``origin``."""
    phi = np.radians(np.asarray(lat_deg, np.float64))
    lam = np.radians(np.asarray(lon_deg, np.float64))
    phi0, lam0 = np.radians(origin_deg[0]), np.radians(origin_deg[1])
    dl = lam - lam0
    h = np.sin((phi - phi0) / 2) ** 2 + np.cos(phi0) * np.cos(phi) * np.sin(dl / 2) ** 2
    c = 2 * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))
    az = np.arctan2(np.sin(dl) * np.cos(phi), np.cos(phi0) * np.sin(phi) - np.sin(phi0) * np.cos(phi) * np.cos(dl))
    return np.stack([EARTH_RADIUS * c * np.sin(az), EARTH_RADIUS * c * np.cos(az)], axis=-1)


def haversine(lat1, lon1, lat2, lon2) -> np.ndarray:
    """Great-circle distance in metres between points given in degrees."""
    p1, p2 = np.radians(lat1), np.radians(lat2)
    h = np.sin((p2 - p1) / 2) ** 2 + np.cos(p1) * np.cos(p2) * np.sin(np.radians(np.asarray(lon2) - lon1) / 2) ** 2
    return 2 * EARTH_RADIUS * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))
