"""Convex building blocks for the procedural object models, in millimetres.

Every function returns a list of convex, watertight ``trimesh.Trimesh`` pieces. An object
is a union of such pieces, so its convex decomposition is exact by construction: physics
uses the pieces as they are (one convex collision shape each) and no approximate
decomposition (CoACD, V-HACD) is needed. Non-convex solids (rings, tubes, helices) are
cut into convex sectors or segments; the finer the cut, the closer to the true shape.

Axes: z is an object's own axis (the axis of revolution of round parts, the length of
bars); every builder centres its result in x and y and starts at z = 0 unless it says
otherwise.
"""

from __future__ import annotations

import numpy as np
import trimesh

Pieces = list[trimesh.Trimesh]


def _hull(points: np.ndarray) -> trimesh.Trimesh:
    return trimesh.Trimesh(vertices=points).convex_hull


def _circle(radius: float, z: float, angles: np.ndarray) -> np.ndarray:
    return np.stack([radius * np.cos(angles), radius * np.sin(angles), np.full_like(angles, z)], axis=1)


def _polygon_radius(sides: int, apothem: float, angles: np.ndarray) -> np.ndarray:
    """Distance from the centre to a regular polygon's edge (``apothem`` = half across flats)."""
    sector = 2 * np.pi / sides
    local = np.mod(angles, sector) - sector / 2
    return apothem / np.cos(local)


def cylinder(radius: float, height: float, z0: float = 0.0, sides: int = 24) -> Pieces:
    return frustum(radius, radius, height, z0, sides)


def frustum(radius0: float, radius1: float, height: float, z0: float = 0.0, sides: int = 24) -> Pieces:
    """A truncated cone: radius ``radius0`` at z0, ``radius1`` at z0 + height (either may be ~0)."""
    angles = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    r0, r1 = max(radius0, 1e-3), max(radius1, 1e-3)
    return [_hull(np.concatenate([_circle(r0, z0, angles), _circle(r1, z0 + height, angles)]))]


def prism(sides: int, across_flats: float, height: float, z0: float = 0.0) -> Pieces:
    """A regular polygonal prism (``sides`` = 6: a hexagon) measured across its flats."""
    angles = np.pi / sides + np.linspace(0, 2 * np.pi, sides, endpoint=False)
    corner = across_flats / 2 / np.cos(np.pi / sides)
    return [_hull(np.concatenate([_circle(corner, z0, angles), _circle(corner, z0 + height, angles)]))]


def box(size: tuple[float, float, float], centre: tuple[float, float, float] = (0, 0, 0)) -> Pieces:
    piece = trimesh.creation.box(extents=size)
    piece.apply_translation(centre)
    return [piece]


def sphere(radius: float, centre: tuple[float, float, float] = (0, 0, 0)) -> Pieces:
    piece = trimesh.creation.icosphere(subdivisions=2, radius=radius)
    piece.apply_translation(centre)
    return [piece]


def rod(p0: tuple[float, float, float], p1: tuple[float, float, float], radius: float, sides: int = 10) -> Pieces:
    """A capsule from ``p0`` to ``p1`` (the convex hull of two spheres)."""
    ball = trimesh.creation.icosphere(subdivisions=1, radius=radius).vertices
    return [_hull(np.concatenate([ball + np.asarray(p0), ball + np.asarray(p1)]))]


def ring(inner: float, outer: float, height: float, z0: float = 0.0, sectors: int = 12,
         outer_sides: int = 0, arc: float = 2 * np.pi) -> Pieces:
    """A tube of ``inner``/``outer`` radius cut into convex sectors.

    ``outer_sides`` > 0 makes the outside a regular polygon with that apothem (a hex nut is
    ``outer_sides=6``); ``arc`` < 2 pi leaves a gap (a circlip).
    """
    pieces = []
    edges = np.linspace(0, arc, sectors + 1)
    for a0, a1 in zip(edges[:-1], edges[1:], strict=True):
        angles = np.linspace(a0, a1, 5)
        radii = _polygon_radius(outer_sides, outer, angles) if outer_sides else np.full_like(angles, outer)
        outside = np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
        inside = np.stack([inner * np.cos(angles), inner * np.sin(angles)], axis=1)
        flat = np.concatenate([outside, inside])
        points = np.concatenate([np.c_[flat, np.full(len(flat), z0)], np.c_[flat, np.full(len(flat), z0 + height)]])
        pieces.append(_hull(points))
    return pieces


def torus(major: float, minor: float, segments: int = 16, z0: float = 0.0) -> Pieces:
    """A torus lying flat (axis z), bottom at ``z0``, cut into ``segments`` convex pieces."""
    pieces = []
    edges = np.linspace(0, 2 * np.pi, segments + 1)
    tube = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    for a0, a1 in zip(edges[:-1], edges[1:], strict=True):
        points = []
        for a in (a0, a1):
            r = major + minor * np.cos(tube)
            points.append(np.stack([r * np.cos(a), r * np.sin(a), z0 + minor + minor * np.sin(tube)], axis=1))
        pieces.append(_hull(np.concatenate(points)))
    return pieces


def helix(coil_radius: float, wire_radius: float, length: float, turns: float, per_turn: int = 8) -> Pieces:
    """A coil spring along z: capsules between consecutive points of a helix."""
    n = max(2, int(round(turns * per_turn)))
    t = np.linspace(0, 2 * np.pi * turns, n + 1)
    z = wire_radius + np.linspace(0, length - 2 * wire_radius, n + 1)
    points = np.stack([coil_radius * np.cos(t), coil_radius * np.sin(t), z], axis=1)
    pieces: Pieces = []
    for p0, p1 in zip(points[:-1], points[1:], strict=True):
        pieces += rod(tuple(p0), tuple(p1), wire_radius)
    return pieces


def moved(pieces: Pieces, translation: tuple[float, float, float] = (0, 0, 0),
          rotate_to_x: bool = False) -> Pieces:
    """Copies of ``pieces``, first turned so that their z axis points along x (when asked),
    then shifted by ``translation``."""
    out = []
    for piece in pieces:
        piece = piece.copy()
        if rotate_to_x:
            piece.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
        piece.apply_translation(translation)
        out.append(piece)
    return out
