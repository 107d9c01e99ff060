"""The one world the scenes stage renders and the grasp task runs in.

The detector trains on the scenes stage's images and runs on the grasp task's camera
frames, so everything an image depends on is written here once and read by both
(:mod:`pipeline.vision.scene` and :mod:`pipeline.grasping.task`): the tray and floor, the
objects' physics and render materials, a scene's colours (:class:`SceneLook`, drawn from
the scene's seed), the light (:class:`Light`), the camera's shader, clip planes and float
depth, the rule for an object being inside the tray, and the relation "i lies on j"
(:func:`support_pairs`, from the contact forces) that the optimal plans are scored by.

Units: metres and SAPIEN's world frame (z up, tray floor top at z = 0, tray centred on the
origin with its length along x).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pipeline.params.vision import LightingParams
from pipeline.vision.catalogue import ObjectClass
from pipeline.vision.shapes import MATERIALS

MM = 1e-3
TRAY_THICKNESS = 0.03          # m, floor and walls (thick: small fast parts must not tunnel through)
FLOOR_Z = -TRAY_THICKNESS      # the ground under the tray
STATIC_FRICTION, DYNAMIC_FRICTION, RESTITUTION = 0.8, 0.6, 0.0   # every object's PhysX material
SHADER = "default"             # SAPIEN's shader pack: Color, Position (float depth) and Segmentation
CAMERA_NEAR_M, CAMERA_FAR_M = 0.05, 3.0
INSIDE_MARGIN_M = 0.01         # an object's centre of mass this far over a wall still lies in the tray ...
INSIDE_BELOW_M = 0.005         # ... between this far below the floor ...
INSIDE_ABOVE_WALL_M = 0.3      # ... and this far above the walls' top (a high pile)
G = 9.81                       # m/s^2
MIN_WEIGHT_SHARE = 0.1         # i lies on j when the contacts with j hold up at least this share of i's weight
METALS = ("steel", "dark_steel", "brass", "aluminium", "lead")
# a plane's visual and collision shape lie in its local y-z plane: turned about y, the plane is the floor
_PLANE_Q = [0.7071068, 0.0, -0.7071068, 0.0]


def tray_boxes(tray_mm: Sequence[float]) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """The tray as ``(half_size, centre)`` boxes (metres): the floor (top face at z = 0)
    and four walls, ``tray_mm`` = inner length (x), width (y), wall height."""
    length, width, wall = (x * MM for x in tray_mm)
    t = TRAY_THICKNESS
    return [((length / 2 + t, width / 2 + t, t / 2), (0, 0, -t / 2)),
            ((t / 2, width / 2 + t, wall / 2), (length / 2 + t / 2, 0, wall / 2)),
            ((t / 2, width / 2 + t, wall / 2), (-length / 2 - t / 2, 0, wall / 2)),
            ((length / 2 + t, t / 2, wall / 2), (0, width / 2 + t / 2, wall / 2)),
            ((length / 2 + t, t / 2, wall / 2), (0, -width / 2 - t / 2, wall / 2))]


def inside_tray(centre_of_mass: Sequence[float], tray_mm: Sequence[float]) -> bool:
    """Whether an object whose centre of mass is at ``centre_of_mass`` (m) lies in the tray:
    over its floor (``INSIDE_MARGIN_M`` of slack at the walls), not under it, not flung out."""
    length, width, wall = (x * MM for x in tray_mm)
    x, y, z = (float(v) for v in centre_of_mass)
    return (abs(x) < length / 2 + INSIDE_MARGIN_M and abs(y) < width / 2 + INSIDE_MARGIN_M
            and -INSIDE_BELOW_M < z < wall + INSIDE_ABOVE_WALL_M)


def support_pairs(contacts, index: dict[int, int], weights: dict[int, float], normal_deg: float,
                  min_share: float = MIN_WEIGHT_SHARE) -> list[tuple[int, int]]:
    """``(i, j)`` for every object i that bears weight on object j, from the PhysX
    ``contacts`` of one simulation step (read once the objects rest): the net upward force
    j's contacts put on i is at least ``min_share`` of i's weight.

    A contact point's ``impulse`` is what ``bodies[1]`` gives ``bodies[0]`` over the step
    (along its normal, from 1 to 0); its vertical part says who holds up whom, so a long
    object lying across a short one is oriented by the force, not by the heights of their
    centres of mass. Points whose normal is more than ``normal_deg`` off vertical are side
    contacts and carry no weight here. Two objects hooked into each other (a key through a
    gasket) push each other up at different points: the net force decides, and any longer
    cycle loses its weakest pair, so the relation is a partial order that removal plans
    can follow. ``index`` maps a body's entity ``per_scene_id`` to its object index (other
    bodies, the tray and the robot, are ignored); ``weights`` gives an object's weight as
    an impulse over one step, ``m g dt``."""
    cos_limit = np.cos(np.deg2rad(normal_deg))
    lift: dict[tuple[int, int], float] = {}
    for contact in contacts:
        a, b = (index.get(body.entity.per_scene_id) for body in contact.bodies)
        if a is None or b is None or a == b:
            continue
        up = sum(float(p.impulse[2]) for p in contact.points if abs(p.normal[2]) >= cos_limit)   # on a, from b
        if up:
            pair = (a, b) if up > 0 else (b, a)
            lift[pair] = lift.get(pair, 0.0) + abs(up)
    shares = {(i, j): (force - lift.get((j, i), 0.0)) / weights[i] for (i, j), force in lift.items()}
    above: dict[int, set[int]] = {}     # j -> the objects kept as lying on j

    def reaches(start: int, goal: int) -> bool:   # goal lies on start, directly or through others
        frontier, seen = [start], {start}
        while frontier:
            for i in above.get(frontier.pop(), ()):
                if i == goal:
                    return True
                if i not in seen:
                    seen.add(i)
                    frontier.append(i)
        return False

    kept = []
    for (i, j), share in sorted(shares.items(), key=lambda kv: (-kv[1], kv[0])):   # strongest first
        if share >= min_share and not reaches(i, j):      # j lying on i already: a cycle
            above.setdefault(j, set()).add(i)
            kept.append((i, j))
    return sorted(kept)


def physics_material():
    """The PhysX material of every object (the tray and floor keep PhysX's default)."""
    import sapien

    return sapien.physx.PhysxMaterial(static_friction=STATIC_FRICTION, dynamic_friction=DYNAMIC_FRICTION,
                                      restitution=RESTITUTION)


@dataclass(frozen=True)
class Finish:
    """How an object's surface renders: linear RGB base colour, metallic, roughness."""

    colour: tuple[float, float, float]
    metallic: float
    roughness: float

    def material(self):
        import sapien

        return sapien.render.RenderMaterial(base_color=[*self.colour, 1.0], metallic=self.metallic,
                                            roughness=self.roughness)


@dataclass(frozen=True)
class SceneLook:
    """A scene's colours: the floor, the tray and one :class:`Finish` an object, drawn from
    the scene's seed alone (:meth:`draw`), so the scenes stage and the grasp task show the
    same scene alike."""

    floor: Finish
    tray: Finish
    objects: tuple[Finish, ...]

    @classmethod
    def draw(cls, seed: int, classes: Sequence[ObjectClass], colour_jitter: float) -> SceneLook:
        """Per object (``classes``, in the scene's object order) its material's colour,
        jittered +- ``colour_jitter`` a channel, and a random roughness; metals shine."""
        rng = np.random.default_rng([seed, 2])
        floor = Finish(tuple(float(v) for v in rng.uniform(0.3, 0.9, size=3)), 0.0, 0.9)
        tray = Finish(tuple(float(v) for v in rng.uniform(0.15, 0.85, size=3)), 0.0, 0.8)
        objects = []
        for c in classes:
            base, _ = MATERIALS[c.material]
            colour = np.clip(np.asarray(base) + rng.uniform(-colour_jitter, colour_jitter, size=3), 0, 1)
            objects.append(Finish(tuple(float(v) for v in colour), 0.8 if c.material in METALS else 0.0,
                                  float(rng.uniform(0.3, 0.7))))
        return cls(floor, tray, tuple(objects))


@dataclass(frozen=True)
class Light:
    """An ambient light and one directional light (``direction`` it shines along)."""

    ambient: float
    intensity: float
    direction: tuple[float, float, float]

    @classmethod
    def draw(cls, rng: np.random.Generator, lighting: LightingParams) -> Light:
        """Ambient and intensity within ``lighting``, a direction up to about 40 deg off vertical."""
        ambient = float(rng.uniform(*lighting.ambient))
        intensity = float(rng.uniform(*lighting.intensity))
        direction = np.array([*rng.uniform(-0.6, 0.6, size=2), -1.0])
        return cls(ambient, intensity, tuple(float(v) for v in direction))

    def record(self) -> dict:
        return {"ambient": self.ambient, "intensity": self.intensity, "direction": list(self.direction)}


def build_tray(builder, tray_mm: Sequence[float], finish: Finish | None, collision: bool):
    """Add the tray's boxes to an actor ``builder`` (SAPIEN's or ManiSkill's): visuals in
    ``finish`` (None: no visuals), collision boxes when ``collision``."""
    import sapien

    material = None if finish is None else finish.material()
    for half, centre in tray_boxes(tray_mm):
        if collision:
            builder.add_box_collision(sapien.Pose(centre), half_size=half)
        if material is not None:
            builder.add_box_visual(sapien.Pose(centre), half_size=half, material=material)
    return builder


def build_floor(builder, finish: Finish | None, collision: bool):
    """Add the plain floor at ``FLOOR_Z`` to an actor ``builder``: a visual plane in
    ``finish`` (None: none) and its collision plane when ``collision``."""
    import sapien

    pose = sapien.Pose([0.0, 0.0, FLOOR_Z], _PLANE_Q)
    if collision:
        builder.add_plane_collision(pose)
    if finish is not None:
        builder.add_plane_visual(pose, [10.0, 10.0, 10.0], finish.material())
    return builder
