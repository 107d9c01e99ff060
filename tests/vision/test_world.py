"""One world: a scene rendered by the scenes stage and by the grasp task gives the same
image, depth and masks (the detector sees in the grasp loop what it was trained on); and
the world's shared rules."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.params import load_params
from pipeline.vision.catalogue import read_catalogue
from pipeline.vision.world import G, Light, SceneLook, inside_tray, support_pairs
from tests.conftest import REPO

TRAY = [360.0, 270.0, 45.0]


def test_inside_the_tray_is_one_rule_on_the_centre_of_mass():
    assert inside_tray([0.0, 0.0, 0.01], TRAY)
    assert inside_tray([0.185, 0.0, 0.01], TRAY)          # 5 mm over the wall's inner face: on the wall
    assert not inside_tray([0.2, 0.0, 0.01], TRAY)        # beyond the wall
    assert not inside_tray([0.0, 0.0, -0.02], TRAY)       # under the floor (fell through)
    assert not inside_tray([0.0, 0.0, 0.5], TRAY)         # flung out


def test_a_scenes_look_and_light_depend_on_its_seed_alone(objects_dir):
    classes = read_catalogue(objects_dir)[:3]
    lighting = load_params(REPO / "params.yaml").scenes.lighting
    assert SceneLook.draw(7, classes, 0.08) == SceneLook.draw(7, classes, 0.08) != SceneLook.draw(8, classes, 0.08)
    assert len(SceneLook.draw(7, classes, 0.08).objects) == 3
    light = Light.draw(np.random.default_rng(1), lighting)
    assert lighting.ambient[0] <= light.ambient <= lighting.ambient[1] and light.direction[2] == -1.0


def _contact(a: int, b: int, impulse_z: float, normal_z: float = 1.0):
    """A PhysX contact stand-in: body a pushed up by ``impulse_z`` from body b."""
    from types import SimpleNamespace

    body = lambda k: SimpleNamespace(entity=SimpleNamespace(per_scene_id=100 + k))  # noqa: E731
    point = SimpleNamespace(impulse=[0.0, 0.0, impulse_z], normal=[0.0, 0.0, normal_z])
    return SimpleNamespace(bodies=[body(a), body(b)], points=[point])


def test_hooked_objects_are_ordered_by_the_net_force_and_cycles_lose_their_weakest_pair():
    index = {100 + k: k for k in range(6)}
    weights = dict.fromkeys(range(6), 1.0)
    contacts = [_contact(0, 1, 0.5), _contact(1, 0, 0.3),        # 0 and 1 hooked: 0 on 1 by 0.2 net
                _contact(2, 3, 0.5), _contact(3, 4, 0.4), _contact(4, 2, 0.2),   # a 3-cycle
                _contact(5, 0, 0.05),                            # too little of 5's weight
                _contact(5, 1, 0.9, normal_z=0.1)]               # a side contact carries none
    assert support_pairs(contacts, index, weights, normal_deg=50) == [(0, 1), (2, 3), (3, 4)]
    assert support_pairs([_contact(1, 0, -0.4)], index, weights, normal_deg=50) == [(0, 1)]   # by the sign


@pytest.mark.sim   # SAPIEN physics
def test_weight_bearing_on_a_hand_made_stack():
    """A bar resting across two blocks bears on both; a block beside another, touching it,
    bears on nothing; a light plank whose end rests on a small cube bears on the cube (a
    tenth of its weight or more), not the other way round."""
    import sapien

    sapien.physx.set_shape_config(contact_offset=0.001, rest_offset=0.0)
    scene = sapien.Scene(systems=[sapien.physx.PhysxCpuSystem()])
    dt = 1 / 240
    scene.set_timestep(dt)
    scene.add_ground(0.0, render=False)

    def box(half, centre, density=1000.0):
        builder = scene.create_actor_builder()
        builder.add_box_collision(half_size=half, density=density)
        builder.set_initial_pose(sapien.Pose(centre))
        return builder.build()

    actors = [box([0.02, 0.02, 0.02], [-0.05, 0.0, 0.02]),          # 0: block
              box([0.02, 0.02, 0.02], [0.05, 0.0, 0.02]),           # 1: block
              box([0.08, 0.01, 0.005], [0.0, 0.0, 0.045]),          # 2: the bar across 0 and 1
              box([0.02, 0.02, 0.02], [0.05, 0.0401, 0.02]),        # 3: beside 1, touching it
              box([0.004, 0.004, 0.004], [0.2, 0.0, 0.004]),        # 4: a small cube ...
              box([0.15, 0.01, 0.002], [0.31, 0.0, 0.0098], 20.0)]  # 5: ... under a long light plank's end
    for _ in range(240):
        scene.step()
    index = {a.per_scene_id: k for k, a in enumerate(actors)}
    weights = {k: a.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent).mass * G * dt
               for k, a in enumerate(actors)}
    pairs = support_pairs(scene.get_contacts(), index, weights, normal_deg=50)
    assert (2, 0) in pairs and (2, 1) in pairs
    assert not any(3 in pair for pair in pairs)
    assert (5, 4) in pairs and (4, 5) not in pairs
    assert pairs == [(2, 0), (2, 1), (5, 4)]


SCENE = [("Valve_Body", [0.03, -0.02, 0.02, 1.0, 0.0, 0.0, 0.0]),
         ("Beaker", [-0.08, 0.05, 0.0, 1.0, 0.0, 0.0, 0.0]),
         ("Locknut_M10x1", [0.09, 0.06, 0.02, 0.7071068, 0.7071068, 0.0, 0.0])]


@pytest.mark.sim   # SAPIEN and ManiSkill rendering
def test_the_scenes_stage_and_the_grasp_task_render_a_scene_alike(objects_dir):
    import sapien

    from pipeline.grasping.episode import capture
    from pipeline.grasping.task import BinPickConfig, make_env
    from pipeline.vision.scene import ScenePlan, StackedScene, Studio, look_at
    from pipeline.vision.vulkan import ensure_vulkan

    ensure_vulkan()
    params = load_params(REPO / "params.yaml")
    classes = read_catalogue(objects_dir)
    by_name = {c.name: c for c in classes}
    seed = 11
    annotation = {"scene": "same_world", "family": "HTRV", "split": "test", "seed": seed, "on": [],
                  "objects": [{"object": k, "class_id": by_name[n].id, "name": n, "pose": pose}
                              for k, (n, pose) in enumerate(SCENE)]}
    env = make_env(BinPickConfig.from_params(classes, str(objects_dir), params.scenes, params.grasp),
                   params.grasp.sim_backend)
    try:
        env.reset(seed=0, options={"reconfigure": True, "scene": annotation})
        robot = env.unwrapped.agent.robot          # folded away, out of the camera's view
        robot.set_qpos(robot.get_qpos() * 0 + np.array([0, -1.2, 0, -2.8, 0, 1.6, 0.8, 0.04, 0.04]))
        task = capture(env)
        light = env.unwrapped.light
    finally:
        env.close()
    assert light == Light.draw(np.random.default_rng([seed, 3]), params.scenes.lighting)   # from the seed alone

    studio = Studio(params.scenes)
    plan = ScenePlan(0, "HTRV", tuple(by_name[n].id for n, _ in SCENE), seed, "test")
    scene = StackedScene(studio, plan, classes, objects_dir, params.scenes)
    for k, (_, pose) in enumerate(SCENE):
        scene.place(k, pose)
    eye = np.array([0.0, 0.0, params.grasp.camera_height_m])
    view = scene.render_at(sapien.Pose(eye, look_at(eye, np.zeros(3), np.array([0.0, 1.0, 0.0]))), light)
    scene.clear()

    assert np.allclose(view.intrinsic, task.intrinsic, atol=1e-6)
    assert np.allclose(np.linalg.inv(task.cam2world)[:3], view.extrinsic, atol=1e-6)
    for k in range(len(SCENE)):      # the same pixels show each object
        a, b = view.instances == k, task.segmentation == k
        assert a.sum() > 100 and (a & b).sum() / (a | b).sum() > 0.98, SCENE[k][0]
    depth = np.abs(view.depth_m - task.depth_m)
    assert view.depth_m.dtype == task.depth_m.dtype == np.float32 and np.percentile(depth, 99) < 1e-3
    colour = np.abs(view.rgb.astype(int) - task.rgb.astype(int)).max(axis=-1)
    assert np.mean(colour <= 3) > 0.99, f"the images differ: {colour.mean():.2f} levels on average"
