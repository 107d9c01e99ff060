"""One stacked scene in SAPIEN: a tray, objects dropped into it and settled, rendered views.

``StackedScene(studio, plan, classes, objects_dir, params)`` builds the tray in a fresh
physics world of its own; ``settle()`` drops the plan's objects into it in waves, from
random poses above the pile, and runs physics until they rest; ``support()`` reads which
object lies on which from the contacts; ``render(rng)`` shows visual copies of the settled
objects in the process's :class:`Studio` (render scene, camera, light) and takes one
randomised view (camera, lights), a :class:`View`.

The tray, floor, materials, colours, light, shader and the inside-the-tray rule are the
world's (:mod:`pipeline.vision.world`), shared with the grasp task. Units: metres and
SAPIEN's world frame (z up, tray floor at z = 0, tray centred on the origin, its length
along x). Images are ``height x width``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.params.vision import ScenesParams
from pipeline.vision.catalogue import ObjectClass
from pipeline.vision.objects import read_pieces
from pipeline.vision.shapes import MATERIALS
from pipeline.vision.world import (
    CAMERA_FAR_M,
    CAMERA_NEAR_M,
    FLOOR_Z,
    MM,
    SHADER,
    G,
    Light,
    SceneLook,
    build_floor,
    build_tray,
    inside_tray,
    physics_material,
    support_pairs,
)


@dataclass(frozen=True)
class ScenePlan:
    """What one scene holds: ``class_ids`` of its objects (repeats allowed), those of
    ``product`` filled up from its ``family``; ``seed`` drives every random choice of the
    scene; ``split`` its dataset split; ``views`` the views rendered of it (None:
    ``scenes.views_per_scene``)."""

    index: int
    family: str
    class_ids: tuple[int, ...]
    seed: int
    split: str
    product: str = ""
    views: int | None = None

    @property
    def name(self) -> str:
        return f"scene_{self.index:04d}"


@dataclass
class View:
    """One rendered view. ``instances`` holds, per pixel, the index of the object seen
    there in the scene's object list, or -1 (tray, floor); ``amodal`` the object's whole
    projected silhouette, seen or hidden."""

    rgb: np.ndarray            # (H, W, 3) uint8
    depth_m: np.ndarray        # (H, W) float32, distance along the optical axis; 0 where nothing
    instances: np.ndarray      # (H, W) int16
    amodal: list[np.ndarray]   # per object (H, W) bool
    intrinsic: np.ndarray      # (3, 3)
    extrinsic: np.ndarray      # (3, 4) world -> camera, OpenCV axes
    light: dict


def _random_quaternion(rng: np.random.Generator) -> list[float]:
    """A uniformly random rotation as a (w, x, y, z) quaternion."""
    q = rng.normal(size=4)
    return list(q / np.linalg.norm(q))


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> list[float]:
    """The (w, x, y, z) orientation of a SAPIEN camera at ``eye`` looking at ``target``
    (SAPIEN cameras look along their x axis, y to the left, z up)."""
    from transforms3d.quaternions import mat2quat

    forward = (target - eye) / np.linalg.norm(target - eye)
    left = np.cross(up, forward)
    left /= np.linalg.norm(left)
    return list(mat2quat(np.stack([forward, left, np.cross(forward, left)], axis=1)))


class Studio:
    """The render scene, camera and light that every stacked scene of a process reuses (a
    scene brings its own tray and floor, in its colours): a new ``sapien.Scene`` and camera
    cost seconds of pipeline set-up on the CPU renderer, while swapping the visual actors in
    one scene costs milliseconds. Physics never runs here (each stacked scene has a fresh
    physics world of its own)."""

    def __init__(self, params: ScenesParams):
        import sapien

        # ManiSkill, once imported in the process, leaves the global choice at its "minimal" pack
        sapien.render.set_camera_shader_dir(SHADER)
        self.scene = sapien.Scene()
        self.camera = self.scene.add_camera("camera", params.image_width, params.image_height,
                                            np.deg2rad(params.camera.fovy_deg), CAMERA_NEAR_M, CAMERA_FAR_M)
        half = max(params.tray_mm) * MM   # the shadow map covers the tray, not SAPIEN's default 10 m
        self.light = self.scene.add_directional_light([0, 0, -1], [1, 1, 1], shadow=params.shadows,
                                                      shadow_scale=half, shadow_near=-1.0, shadow_far=1.0,
                                                      shadow_map_size=1024)


class StackedScene:
    """One :class:`ScenePlan`: its own physics world (fresh, so the same plan settles the
    same whatever was simulated before in the process), and visual copies of the settled
    objects in a :class:`Studio` to render. Call :meth:`clear` when done, before the studio
    shows the next scene."""

    def __init__(self, studio: Studio, plan: ScenePlan, classes: list[ObjectClass], objects_dir: Path,
                 params: ScenesParams):
        import sapien

        self.plan = plan
        self.params = params
        self.rng = np.random.default_rng(plan.seed)
        sapien.physx.set_shape_config(contact_offset=params.contact_offset_mm * MM, rest_offset=0.0)
        self.physics = sapien.Scene(systems=[sapien.physx.PhysxCpuSystem()])
        self.physics.set_timestep(1.0 / params.physics_hz)
        self.physics.add_ground(FLOOR_Z, render=False)
        self.studio = studio
        self.camera, self.light = studio.camera, studio.light
        self.classes = [classes[c] for c in plan.class_ids]
        self._objects_dir = Path(objects_dir)
        self._pieces = {c.id: read_pieces(self._objects_dir / c.collision_mesh) for c in self.classes}
        self.look = SceneLook.draw(plan.seed, self.classes, params.colour_jitter)
        solid = build_tray(self.physics.create_actor_builder(), params.tray_mm, None, collision=True)
        self.tray = solid.build_static(name="tray")
        visual = build_floor(studio.scene.create_actor_builder(), self.look.floor, collision=False)
        visual = build_tray(visual, params.tray_mm, self.look.tray, collision=False)
        self._tray_visual = visual.build_static(name="tray")   # with the floor: the studio shows one scene
        self._radii = [float(np.linalg.norm(c.size_mm)) / 2 * MM for c in self.classes]
        self.actors: list = [None] * len(self.classes)    # physics bodies, built as they are dropped (settle)
        self._visuals: list = []                          # their copies in the studio (render)

    def clear(self) -> None:
        """Remove this scene's tray and objects from the studio."""
        for actor in [self._tray_visual, *self._visuals]:
            if actor is not None:
                self.studio.scene.remove_entity(actor)
        self._visuals = []

    # ---- building -----------------------------------------------------------------
    def _build_object(self, k: int, c: ObjectClass):
        builder = self.physics.create_actor_builder()
        builder.add_multiple_convex_collisions_from_file(str(self._objects_dir / c.collision_mesh),
                                                         material=physics_material(), density=MATERIALS[c.material][1])
        return builder.build(name=f"{k}:{c.name}")

    def _show(self) -> None:
        """Put a visual copy of every object in the studio at its settled pose (once)."""
        if self._visuals:
            return
        for k, (actor, c) in enumerate(zip(self.actors, self.classes, strict=True)):
            if actor is None:
                self._visuals.append(None)
                continue
            builder = self.studio.scene.create_actor_builder()
            builder.add_visual_from_file(str(self._objects_dir / c.visual_mesh),
                                         material=self.look.objects[k].material())
            builder.set_initial_pose(actor.pose)
            self._visuals.append(builder.build_static(name=f"{k}:{c.name}"))

    def _drop_wave(self, wave: list[int]) -> None:
        """Place the objects ``wave`` above the middle ``drop_area`` of the tray at random
        orientations, each ``drop_height_mm`` above the pile so far, their bounding spheres
        clear of each other."""
        import sapien

        length, width, _ = (x * MM for x in self.params.tray_mm)
        low, high = (x * MM for x in self.params.drop_height_mm)
        half_x, half_y = length * self.params.drop_area / 2, width * self.params.drop_area / 2
        pile_top = max((self._centre_of_mass(a)[2] + r for a, r in zip(self.actors, self._radii, strict=True)
                        if a is not None), default=0.0)
        placed: list[tuple[np.ndarray, float]] = []
        for k in wave:
            radius = self._radii[k]
            z = pile_top + radius + self.rng.uniform(low, high)
            for _ in range(100):
                centre = np.array([self.rng.uniform(-half_x, half_x), self.rng.uniform(-half_y, half_y), z])
                if all(np.linalg.norm(centre - o) > radius + r for o, r in placed):
                    break
                z += radius / 10    # crowded: rise
            placed.append((centre, radius))
            actor = self._build_object(k, self.classes[k])
            # the pose is the mesh frame's: put the centre of mass at the chosen point
            body = actor.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
            body.set_max_depenetration_velocity(0.5)
            rotation = sapien.Pose([0, 0, 0], _random_quaternion(self.rng))
            offset = (rotation * body.cmass_local_pose).p
            actor.set_pose(sapien.Pose(centre - offset, rotation.q))
            self.actors[k] = actor

    def place(self, k: int, pose: list[float]) -> None:
        """Put object ``k`` at ``pose`` = ``[x, y, z, qw, qx, qy, qz]`` (its mesh frame, as
        in the annotations), building it if needed; :meth:`settle` drops only the others."""
        import sapien

        if self.actors[k] is None:
            self.actors[k] = self._build_object(k, self.classes[k])
        self.actors[k].set_pose(sapien.Pose(pose[:3], pose[3:]))

    # ---- physics ------------------------------------------------------------------
    def settle(self) -> dict:
        """Drop the objects not yet placed in waves of ``drop_wave_size`` (``drop_wave_s``
        apart), then step until every object rests (at least ``settle_s``, at most
        ``settle_max_s`` in all); objects that left the tray are removed. Returns
        ``{"seconds", "rested", "removed": [object indices]}``."""
        order = [int(k) for k in self.rng.permutation(len(self.classes)) if self.actors[k] is None]
        size = self.params.drop_wave_size
        wave_steps = int(self.params.drop_wave_s * self.params.physics_hz)
        step = 0
        for start in range(0, len(order), size):
            self._drop_wave(order[start:start + size])
            for _ in range(wave_steps):
                self.physics.step()
            step += wave_steps
        steps_min = step + int(self.params.settle_s * self.params.physics_hz)
        steps_max = step + int(self.params.settle_max_s * self.params.physics_hz)
        rested = False
        while step < steps_max:
            for _ in range(60):
                self.physics.step()
            step += 60
            if step >= steps_min and self._max_speed() < self.params.rest_speed_mm_s * MM:
                rested = True
                break
        removed = [k for k, a in enumerate(self.actors) if a is not None and not self._inside(a)]
        for k in removed:
            self.physics.remove_entity(self.actors[k])
            self.actors[k] = None
        if removed:
            self.physics.step()  # refresh the contact list: it still names the removed bodies
        return {"seconds": step / self.params.physics_hz, "rested": rested, "removed": removed}

    def _bodies(self):
        import sapien

        return [a.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent) if a is not None else None
                for a in self.actors]

    def _max_speed(self) -> float:
        speeds = [np.linalg.norm(b.linear_velocity) for b in self._bodies() if b is not None]
        return float(max(speeds, default=0.0))

    def _centre_of_mass(self, actor) -> np.ndarray:
        import sapien

        body = actor.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        return (actor.pose * body.cmass_local_pose).p

    def _inside(self, actor) -> bool:
        return inside_tray(self._centre_of_mass(actor), self.params.tray_mm)

    def support(self) -> list[tuple[int, int]]:
        """``(i, j)`` for every object i that lies on object j: j's contacts hold up part of
        i's weight (:func:`pipeline.vision.world.support_pairs`, the last step's contacts)."""
        index = {a.per_scene_id: k for k, a in enumerate(self.actors) if a is not None}
        dt = 1.0 / self.params.physics_hz
        weights = {k: b.mass * G * dt for k, b in enumerate(self._bodies()) if b is not None}
        return support_pairs(self.physics.get_contacts(), index, weights, self.params.support_normal_deg)

    def poses(self) -> list[list[float] | None]:
        """Per object ``[x, y, z, qw, qx, qy, qz]`` (metres), None for a removed object."""
        return [None if a is None else [*map(float, a.pose.p), *map(float, a.pose.q)] for a in self.actors]

    # ---- rendering ----------------------------------------------------------------
    def render(self, rng: np.random.Generator) -> View:
        """One view from a random camera pose and light within the params."""
        import sapien

        cam = self.params.camera
        height = rng.uniform(*cam.height_m)
        tilt = np.deg2rad(rng.uniform(0, cam.tilt_deg))
        azimuth = rng.uniform(0, 2 * np.pi)
        shift = np.array([np.cos(azimuth), np.sin(azimuth), 0]) * np.tan(tilt) * height
        eye = np.array([0, 0, height]) + shift
        target = np.append(rng.uniform(-1, 1, size=2) * cam.target_jitter_mm * MM, 0.0)
        roll = rng.uniform(-cam.roll_deg, cam.roll_deg) * np.pi / 180
        up = np.array([-np.sin(roll), np.cos(roll), 0.0])
        view = self.render_at(sapien.Pose(eye, look_at(eye, target, up)), Light.draw(rng, self.params.lighting))
        view.light.update({"camera_height_m": float(height), "camera_tilt_deg": float(np.rad2deg(tilt))})
        return view

    def render_at(self, camera_pose, light: Light) -> View:
        """One view from the camera at ``camera_pose`` (a ``sapien.Pose``, SAPIEN's camera
        axes) in ``light``."""
        import sapien

        self.camera.entity.set_pose(camera_pose)
        self._show()
        scene = self.studio.scene
        scene.set_ambient_light([light.ambient] * 3)
        self.light.set_color([light.intensity] * 3)
        self.light.entity.set_pose(sapien.Pose([0, 0, 1], look_at(np.zeros(3), np.asarray(light.direction),
                                                                  np.array([0, 1, 0]))))
        scene.update_render()
        self.camera.take_picture()
        colour = self.camera.get_picture("Color")[..., :3]
        # float, or 8-bit where ManiSkill's "minimal" cameras left the process's picture format
        rgb = colour if colour.dtype == np.uint8 else (np.clip(colour, 0, 1) * 255).astype(np.uint8)
        depth_m = np.maximum(-self.camera.get_picture("Position")[..., 2], 0).astype(np.float32)
        entity_ids = self.camera.get_picture("Segmentation")[..., 1]
        instances = np.full(entity_ids.shape, -1, dtype=np.int16)
        for k, visual in enumerate(self._visuals):
            if visual is not None:
                instances[entity_ids == visual.per_scene_id] = k
        intrinsic = self.camera.get_intrinsic_matrix()
        extrinsic = self.camera.get_extrinsic_matrix()
        amodal = [np.zeros(instances.shape, bool) if a is None else
                  silhouette(self._pieces[c.id], a.pose.to_transformation_matrix(), intrinsic, extrinsic,
                             instances.shape)
                  for a, c in zip(self.actors, self.classes, strict=True)]
        return View(rgb, depth_m, instances, amodal, intrinsic, extrinsic, light.record())


def _fill_convex(mask: np.ndarray, hull: np.ndarray) -> None:
    """Set the pixels of ``mask`` whose centres lie inside the convex polygon ``hull``
    ((n, 2) x, y in pixel units, pixel (i, j) centred at (j + 0.5, i + 0.5))."""
    height, width = mask.shape
    x0, y0 = np.floor(hull.min(axis=0)).astype(int)
    x1, y1 = np.ceil(hull.max(axis=0)).astype(int)
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, width), min(y1, height)
    if x0 >= x1 or y0 >= y1 or len(hull) < 3:
        return
    ys, xs = np.mgrid[y0:y1, x0:x1]
    points = np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5], axis=1)          # (P, 2)
    edges = np.roll(hull, -1, axis=0) - hull                                   # (n, 2)
    rel = points[:, None, :] - hull[None, :, :]                                # (P, n, 2)
    cross = edges[None, :, 0] * rel[..., 1] - edges[None, :, 1] * rel[..., 0]  # (P, n)
    inside = (cross >= 0).all(axis=1) | (cross <= 0).all(axis=1)
    mask[y0:y1, x0:x1] |= inside.reshape(y1 - y0, x1 - x0)


def silhouette(pieces: list[np.ndarray], pose: np.ndarray, intrinsic: np.ndarray, extrinsic: np.ndarray,
               shape: tuple[int, int]) -> np.ndarray:
    """The (H, W) mask of an object made of convex ``pieces`` (vertex arrays, mesh frame) at
    world ``pose`` (4 x 4), projected through the camera and ignoring everything in front of
    it: the object's amodal mask. A convex piece projects to the convex hull of its
    projected vertices; a pixel belongs to it when its centre does (as in rendering)."""
    import cv2

    mask = np.zeros(shape, bool)
    for vertices in pieces:
        world = vertices @ pose[:3, :3].T + pose[:3, 3]
        camera = world @ extrinsic[:, :3].T + extrinsic[:, 3]
        if (camera[:, 2] <= 1e-4).any():
            continue                        # (partly) behind the camera: not in a top view
        pixels = camera @ intrinsic.T
        uv = (pixels[:, :2] / pixels[:, 2:3]).astype(np.float32)
        _fill_convex(mask, cv2.convexHull(uv).reshape(-1, 2).astype(np.float64))
    return mask
