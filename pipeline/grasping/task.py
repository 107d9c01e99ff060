"""The ManiSkill task ``AssemMateBinPick-v1``: a stacked scene of the scenes stage in its tray
in front of a Panda arm, with the overhead RGB-D camera the grasp loop perceives through.

Made the ManiSkill way: one :class:`BaseEnv` subclass registered with ``register_env``,
its configuration at the top (:class:`BinPickConfig`), the scene built in
``_load_scene`` and reset per episode in ``_initialize_episode``::

    env = gym.make("AssemMateBinPick-v1", config=BinPickConfig.from_params(...), sim_backend="physx_cpu",
                   reward_mode="none", control_mode="pd_joint_pos")
    env.reset(seed=0, options={"reconfigure": True, "scene": annotation})   # annotations/scene_NNNN.json

A reconfiguring reset builds the scene afresh (about 0.25 s; the renderer's shaders are
compiled once a process), so an episode never depends on what the process simulated
before. Every object comes from the catalogue's meshes (collision: one convex shape per
piece; visual: the render mesh) at its settled pose (the annotation's mesh-frame pose).
Tray, floor, materials, the scene's colours, its light, the camera's shader (float depth)
and the inside-the-tray rule are the scenes stage's, from :mod:`pipeline.vision.world`:
the detector sees in the grasp loop the world it was trained on.

World frame as in the scenes stage: z up, tray floor top at z = 0, tray centred on the
origin with its length along x; the robot stands at ``robot_base_xyz_m`` facing +x.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sapien
import torch
from mani_skill.agents.robots import Panda
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.render.shaders import ShaderConfig
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.registration import register_env
from mani_skill.utils.structs.types import SceneConfig, SimConfig

from pipeline.grasping.choices import ROBOTS
from pipeline.params.grasp import GraspParams
from pipeline.params.vision import LightingParams, ScenesParams
from pipeline.vision import world
from pipeline.vision.catalogue import ObjectClass
from pipeline.vision.shapes import MATERIALS

ENV_ID = "AssemMateBinPick-v1"
CAMERA = "scene_camera"
PARK_X = 5.0   # m: unused scene objects rest on the floor out here, out of reach and of view
# the world's shader with depth in metres as float32 (ManiSkill's own "default" config rounds it to int16 mm)
FLOAT_DEPTH_SHADER = ShaderConfig(
    shader_pack=world.SHADER,
    texture_names={"Color": ["rgb"], "Position": ["position", "depth"], "Segmentation": ["segmentation"]},
    texture_transforms={"Color": lambda data: {"rgb": (data[..., :3].clamp(0, 1) * 255).to(torch.uint8)},
                        "Position": lambda data: {"position": data[..., :3], "depth": -data[..., [2]]},
                        "Segmentation": lambda data: {"segmentation": data[..., 1][..., None]}})


@dataclass(frozen=True)
class BinPickConfig:
    """Everything the task needs besides the robot and the scene: the catalogue and its mesh
    directory, tray, camera, physics and robot base. Built from params.yaml's ``scenes`` and
    ``grasp`` sections (:meth:`from_params`), which hold every value."""

    classes: tuple[ObjectClass, ...]
    objects_dir: str
    tray_mm: tuple[float, float, float]
    image_size: tuple[int, int]                       # width, height
    fovy_deg: float
    camera_height_m: float
    robot_base_xyz_m: tuple[float, float, float]
    sim_hz: int
    control_hz: int
    contact_offset_mm: float
    support_normal_deg: float
    colour_jitter: float
    lighting: LightingParams
    shadows: bool

    @classmethod
    def from_params(cls, classes: Iterable[ObjectClass], objects_dir: str, scenes: ScenesParams,
                    grasp: GraspParams) -> BinPickConfig:
        """The tray, image, camera optics and materials of the scenes stage; the robot, camera
        height and physics of the grasp stage."""
        return cls(classes=tuple(classes), objects_dir=objects_dir, tray_mm=tuple(scenes.tray_mm),
                   image_size=(scenes.image_width, scenes.image_height), fovy_deg=scenes.camera.fovy_deg,
                   camera_height_m=grasp.camera_height_m, robot_base_xyz_m=tuple(grasp.robot_base_xyz_m),
                   sim_hz=grasp.sim_hz, control_hz=grasp.control_hz, contact_offset_mm=grasp.contact_offset_mm,
                   support_normal_deg=scenes.support_normal_deg, colour_jitter=scenes.colour_jitter,
                   lighting=scenes.lighting, shadows=scenes.shadows)


@register_env(ENV_ID, max_episode_steps=1_000_000)
class BinPickEnv(BaseEnv):
    """Dig parts out of a stacked tray. No reward and no success signal: the grasp loop
    scores episodes itself (``pipeline.grasping.episode``), from :meth:`support` and the
    gripper's hold."""

    SUPPORTED_ROBOTS = list(ROBOTS)
    SUPPORTED_REWARD_MODES = ("none",)
    agent: Panda

    def __init__(self, *args, config: BinPickConfig, robot_uids: str = "panda", **kwargs):
        self.config = config
        self.annotation: dict | None = None   # the loaded scene
        self.objects: list = []               # its actors, one per object with a pose
        self.names: list[str] = []            # their class names
        self.in_scene: list[int] = []         # the objects still in the tray
        self.look: world.SceneLook | None = None     # the loaded scene's colours
        self.light: world.Light | None = None        # and light
        super().__init__(*args, robot_uids=robot_uids, **kwargs)

    # ---- configuration ------------------------------------------------------------
    @property
    def _default_sim_config(self) -> SimConfig:
        return SimConfig(sim_freq=self.config.sim_hz, control_freq=self.config.control_hz,
                         scene_config=SceneConfig(contact_offset=self.config.contact_offset_mm * world.MM,
                                                  enable_enhanced_determinism=True))

    @property
    def _default_sensor_configs(self) -> list[CameraConfig]:
        width, height = self.config.image_size
        pose = sapien_utils.look_at(eye=[0.0, 0.0, self.config.camera_height_m], target=[0.0, 0.0, 0.0],
                                    up=[0.0, 1.0, 0.0])   # image rows along y, as in the scenes stage
        return [CameraConfig(CAMERA, pose=pose, width=width, height=height, fov=np.deg2rad(self.config.fovy_deg),
                             near=world.CAMERA_NEAR_M, far=world.CAMERA_FAR_M, shader_config=FLOAT_DEPTH_SHADER)]

    @property
    def _default_human_render_camera_configs(self) -> CameraConfig:
        pose = sapien_utils.look_at(eye=[0.45, 0.55, 0.55], target=[-0.1, 0.0, 0.05])
        return CameraConfig("render_camera", pose=pose, width=480, height=360, fov=1.0, near=0.05, far=5.0)

    def _load_agent(self, options: dict) -> None:
        super()._load_agent(options, sapien.Pose(p=list(self.config.robot_base_xyz_m)))

    # ---- building -----------------------------------------------------------------
    def _load_scene(self, options: dict) -> None:
        self.annotation = options.get("scene")
        records = (self.annotation or {}).get("objects", [])
        by_name = {c.name: c for c in self.config.classes}
        unknown = [r["name"] for r in records if r["name"] not in by_name]
        if unknown:
            raise ValueError(f"{ENV_ID}: {self.annotation.get('scene')}: {unknown[0]} is not in the catalogue")
        seed = int((self.annotation or {}).get("seed", 0))
        self.look = world.SceneLook.draw(seed, [by_name[r["name"]] for r in records], self.config.colour_jitter)
        floor = world.build_floor(self.scene.create_actor_builder(), self.look.floor, collision=True)
        floor.initial_pose = sapien.Pose()
        floor.build_static(name="ground")
        tray = world.build_tray(self.scene.create_actor_builder(), self.config.tray_mm, self.look.tray, collision=True)
        tray.initial_pose = sapien.Pose()
        self.tray = tray.build_static(name="tray")

        self.objects, self.names = [], []
        directory = Path(self.config.objects_dir)
        for k, record in enumerate(records):
            if record["pose"] is None:
                continue                        # it left the tray while the scene settled
            c = by_name[record["name"]]
            builder = self.scene.create_actor_builder()
            builder.add_multiple_convex_collisions_from_file(str(directory / c.collision_mesh),
                                                             material=world.physics_material(),
                                                             density=MATERIALS[c.material][1])
            builder.add_visual_from_file(str(directory / c.visual_mesh), material=self.look.objects[k].material())
            builder.initial_pose = sapien.Pose(record["pose"][:3], record["pose"][3:])
            self.objects.append(builder.build(name=f"{len(self.objects)}:{c.name}"))
            self.names.append(c.name)

    def _load_lighting(self, options: dict) -> None:
        """The scene's light, drawn from its seed as the scenes stage draws a view's."""
        seed = int((self.annotation or {}).get("seed", 0))
        self.light = world.Light.draw(np.random.default_rng([seed, 3]), self.config.lighting)
        self.scene.set_ambient_light([self.light.ambient] * 3)
        half = max(self.config.tray_mm) * world.MM   # the shadow map covers the tray (as the scenes stage's)
        self.scene.add_directional_light(list(self.light.direction), [self.light.intensity] * 3,
                                         shadow=self.config.shadows, position=[0, 0, 1], shadow_scale=half,
                                         shadow_near=-1.0, shadow_far=1.0, shadow_map_size=1024)

    def _park_pose(self, k: int) -> sapien.Pose:
        return sapien.Pose([PARK_X + 0.4 * (k % 8), 0.4 * (k // 8), 0.2])

    # ---- episodes -----------------------------------------------------------------
    def _initialize_episode(self, env_idx: torch.Tensor, options: dict) -> None:
        qpos = self.agent.keyframes["rest"].qpos
        self.agent.reset(torch.as_tensor(np.asarray(qpos), dtype=torch.float32)[None])
        self.in_scene = list(range(len(self.objects)))
        records = [r for r in (self.annotation or {}).get("objects", []) if r["pose"] is not None]
        for k, record in enumerate(records):
            self._place(k, sapien.Pose(record["pose"][:3], record["pose"][3:]))

    def _place(self, k: int, pose: sapien.Pose) -> None:
        actor = self.objects[k]
        actor.set_pose(pose)
        actor.set_linear_velocity(torch.zeros(1, 3))
        actor.set_angular_velocity(torch.zeros(1, 3))

    def park(self, k: int) -> None:
        """Move object ``k`` off stage (placed outside the tray: out of the scene)."""
        self._place(k, self._park_pose(k))
        if k in self.in_scene:
            self.in_scene.remove(k)

    # ---- state --------------------------------------------------------------------
    def centre_of_mass(self, k: int) -> np.ndarray:
        """World position (m, (3,)) of scene object ``k``'s centre of mass (its mesh origin may
        be far from it: a wrench's is the end of its handle)."""
        actor = self.objects[k]
        body = actor._objs[0].find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        return np.asarray((actor._objs[0].pose * body.cmass_local_pose).p, dtype=np.float64)

    def height(self, k: int) -> float:
        """Height (m) of scene object ``k``'s centre of mass."""
        return float(self.centre_of_mass(k)[2])

    def inside_tray(self, k: int) -> bool:
        """Whether object ``k`` lies in the tray (the world's rule, on its centre of mass)."""
        return world.inside_tray(self.centre_of_mass(k), self.config.tray_mm)

    def support(self) -> list[tuple[int, int]]:
        """``(i, j)``: scene object i (object index) lies on scene object j, from the last
        simulation step's PhysX contacts (the world's rule, :func:`pipeline.vision.world.support_pairs`)."""
        index = {self.objects[k]._objs[0].per_scene_id: k for k in self.in_scene}
        dt = 1.0 / self.config.sim_hz
        weights = {k: self.objects[k]._objs[0].find_component_by_type(sapien.physx.PhysxRigidDynamicComponent).mass
                   * world.G * dt for k in self.in_scene}
        return world.support_pairs(self.scene.px.get_contacts(), index, weights, self.config.support_normal_deg)

    def segmentation_ids(self) -> dict[int, int]:
        """Segmentation id in the camera's picture -> object index, for the scene's objects."""
        return {int(self.objects[k]._objs[0].per_scene_id): k for k in self.in_scene}

    def evaluate(self) -> dict:
        return {}

    def _get_obs_extra(self, info: dict) -> dict:
        return {}


def make_env(config: BinPickConfig, sim_backend: str, human_render: bool = False):
    """The task as the grasp loop drives it: no observations or rewards computed per step
    (the loop renders the scene camera itself), joint-position control, and the render
    device that goes with the physics backend (``grasp.sim_backend``; SAPIEN's CPU renderer
    with ``physx_cpu``)."""
    import gymnasium as gym

    return gym.make(ENV_ID, config=config, obs_mode="none", reward_mode="none", control_mode="pd_joint_pos",
                    sim_backend=sim_backend, render_backend="sapien_cpu" if sim_backend == "physx_cpu" else "gpu",
                    render_mode="rgb_array" if human_render else None)
