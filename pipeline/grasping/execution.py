"""Execute: plan and run the arm's motions with mplib, through ManiSkill's own Panda motion
planning solver (``mani_skill.examples.motionplanning``), in ``pd_joint_pos`` control.

One pick = pre-grasp back along the approach (straight down or tilted), a straight move in
to the grasp, an IK correction of the last millimetres, close, a straight lift (checked: an
object held above the walls), a move to the place pose outside the tray (checked: still
held), open. Every move is a screw motion where one exists (straight, deterministic) and
RRT-Connect otherwise. The tray is in mplib's collision world as boxes; the grasp pose
itself was collision-checked against the scene cloud (``grasp_pose``).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import io
from dataclasses import dataclass

import numpy as np
import sapien

from pipeline.grasping.grasp_pose import GraspPose, finger_opening
from pipeline.params.grasp import GripperParams
from pipeline.vision.world import MM, tray_boxes

PRE_GRASP_M = 0.08     # above the grasp, along the approach
REFINE_STEPS = 8      # control steps at the grasp pose before closing (millimetre parts need the precision)
HOLD_MARGIN_M = 0.02      # a held object's centre of mass is at least this far above the tray walls
FINGER_RANGE_M = (-0.01, 0.04)   # ManiSkill's Panda gripper action -1..1 maps to these finger positions
IK_SEED = 1            # the C library's rand() seed for mplib's IK restarts, every executor (episode) alike
IK_RESTARTS = 4        # IK starts (the current joints, then random ones) for a reachability test


def _seed_ik_restarts(seed: int) -> None:
    """mplib's IK draws its random restart configurations from the C library's ``rand()``
    (pinocchio's ``randomConfiguration``), one process-wide generator that every IK call
    advances. Seeded when an episode's executor is built, which grasps pass the reachability
    test no longer depends on the episodes the process ran before. (RRT-Connect, the fallback
    motion, samples from OMPL's own generator, which mplib does not let us seed.)"""
    ctypes.CDLL(None).srand(seed)


@dataclass(frozen=True)
class PickOutcome:
    """What one pick did: ``lifted`` the object index of the scene object held above the
    tray after the lift (or None), ``reason`` why not when None, ``steps`` control steps,
    ``held_at_close`` whether the fingers held the chosen object once closed, before the
    lift (None when the pick stopped before closing or no object was chosen), ``carried``
    whether the lifted one was still held at the place pose, before the release (None when
    nothing was lifted)."""

    lifted: int | None
    reason: str
    steps: int
    held_at_close: bool | None = None
    carried: bool | None = None     # the lifted object was still in the fingers at the place pose


class Executor:
    """Motions of one env's Panda. ``place_xyz`` is where picked objects are released,
    outside the tray (and outside the camera's view, so the arm waits there to perceive)."""

    def __init__(self, env, place_xyz: list[float], lift_m: float, gripper: GripperParams):
        import mplib.pymp as pymp
        from mani_skill.examples.motionplanning.panda.motionplanner import PandaArmMotionPlanningSolver

        self.env = env
        self.base = env.unwrapped
        _seed_ik_restarts(IK_SEED)
        with contextlib.redirect_stdout(io.StringIO()):
            self.solver = PandaArmMotionPlanningSolver(env, debug=False, vis=False,
                                                       base_pose=self.base.agent.robot.pose,
                                                       visualize_target_grasp_pose=False, print_env_info=False)
        fcl = pymp.collision_detection.fcl
        # the walls only: thin parts are picked with the fingertips on the floor
        for k, (half, centre) in enumerate(tray_boxes(list(self.base.config.tray_mm))[1:]):
            box = fcl.CollisionObject(fcl.Box(2 * np.asarray(half, dtype=np.float64)), np.asarray(centre, float),
                                      np.array([1.0, 0.0, 0.0, 0.0]))
            self.solver.planner.set_normal_object(f"tray_{k}", box)
        self.wall = self.base.config.tray_mm[2] * MM
        self.place = sapien.Pose(place_xyz, [0.0, 1.0, 0.0, 0.0])   # hand pointing down
        self.lift_m = lift_m
        self.gripper = gripper

    def _steps(self) -> int:
        return int(self.solver.elapsed_steps)

    def _move(self, pose: sapien.Pose) -> bool:
        """Move the TCP to ``pose``: a screw motion (deterministic), else RRT-Connect (when
        the straight motion is blocked; OMPL samples at random); False when neither finds
        a plan (the arm stays put)."""
        with contextlib.redirect_stdout(io.StringIO()):   # the solver prints planner failures
            for plan in (self.solver.move_to_pose_with_screw, self.solver.move_to_pose_with_RRTConnect):
                if plan(pose) != -1:
                    return True
        return False

    def _correct(self, pose: sapien.Pose) -> None:
        """Servo the last millimetres: a screw plan ends a few millimetres off its goal,
        too much for a steel ball, so solve IK for ``pose`` from the current joints and hold
        that for ``REFINE_STEPS`` control steps."""
        planner = self.solver.planner
        qpos = self.base.agent.robot.get_qpos().cpu().numpy()[0]
        goal = planner.transform_goal_to_wrt_base(np.concatenate([pose.p, pose.q]))
        status, solutions = planner.IK(goal, qpos, n_init_qpos=1)
        if status != "Success" or not solutions:
            return
        joints = solutions[0][:7]
        for _ in range(REFINE_STEPS):
            self.env.step(np.hstack([joints, self.solver.gripper_state]))
            self.solver.elapsed_steps += 1

    def _preshape(self, grasp: GraspPose) -> float:
        """The finger position (m, per finger) that opens the hand just wider than the span
        it closes on, where the grasp's collision check put the fingers
        (:func:`~pipeline.grasping.grasp_pose.finger_opening`; fully open, 80 mm, they
        would hit neighbours and walls)."""
        return float(min(FINGER_RANGE_M[1], finger_opening(grasp.width, self.gripper)))

    @staticmethod
    def _gripper_action(position: float) -> float:
        low, high = FINGER_RANGE_M
        return float(np.clip(2 * (position - low) / (high - low) - 1, -1, 1))

    def reachable(self, grasp: GraspPose) -> GraspPose | None:
        """``grasp`` or its twin closing the other way round (the same grasp for two
        fingers, the hand turned half a turn: one of them may be outside the wrist's joint
        range), whichever has collision-free IK solutions at the grasp and above it, from
        :data:`IK_RESTARTS` IK starts; None when neither has. A cheap test that saves
        running a pick doomed to "no path"."""
        planner = self.solver.planner
        qpos = self.base.agent.robot.get_qpos().cpu().numpy()[0].copy()
        qpos[7:9] = self._preshape(grasp)
        for closing in (grasp.closing, -grasp.closing):
            pose = self.base.agent.build_grasp_pose(grasp.approach, closing, grasp.centre)
            ok = True
            for p in (grasp.centre - PRE_GRASP_M * grasp.approach, grasp.centre):
                goal = planner.transform_goal_to_wrt_base(np.concatenate([p, pose.q]))
                status, solutions = planner.IK(goal, qpos, n_init_qpos=IK_RESTARTS)
                if status != "Success" or not solutions:
                    ok = False
                    break
            if ok:
                return dataclasses.replace(grasp, closing=closing)
        return None

    def go_to_place(self) -> bool:
        return self._move(self.place)

    def release(self, position: float = FINGER_RANGE_M[1]) -> None:
        """Open the fingers to ``position`` (m each; fully by default)."""
        with contextlib.redirect_stdout(io.StringIO()):
            self.solver.open_gripper(t=10, gripper_state=self._gripper_action(position))

    def held(self) -> int | None:
        """The scene object the gripper holds above the tray walls, if any."""
        for k in list(self.base.in_scene):
            actor = self.base.objects[k]
            if bool(self.base.agent.is_grasping(actor)[0]) and self.base.height(k) > self.wall + HOLD_MARGIN_M:
                return k
        return None

    def pick(self, grasp: GraspPose, chosen: int | None = None) -> PickOutcome:
        """Run one pick at ``grasp`` of the scene object ``chosen`` (the one under the mask,
        if any); ends with the hand at the place pose, open."""
        start = self._steps()
        pose = self.base.agent.build_grasp_pose(grasp.approach, grasp.closing, grasp.centre)
        pre = sapien.Pose(grasp.centre - PRE_GRASP_M * grasp.approach, pose.q)
        self.release(self._preshape(grasp))
        if not self._move(pre):
            self.go_to_place()
            return PickOutcome(None, "no path to the pre-grasp", self._steps() - start)
        if not self._move(pose):
            self.go_to_place()
            return PickOutcome(None, "no path down to the grasp", self._steps() - start)
        self._correct(pose)
        with contextlib.redirect_stdout(io.StringIO()):
            self.solver.close_gripper(t=12)
        held_at_close = (None if chosen is None
                         else bool(self.base.agent.is_grasping(self.base.objects[chosen])[0]))
        lift = sapien.Pose([*grasp.centre[:2], max(grasp.centre[2], self.wall) + self.lift_m], pose.q)
        self._move(lift)
        lifted = self.held()
        if lifted is None:
            self.release()
        self.go_to_place()
        carried = None if lifted is None else bool(self.base.agent.is_grasping(self.base.objects[lifted])[0])
        self.release()
        return PickOutcome(lifted, "" if lifted is not None else "nothing held after the lift",
                           self._steps() - start, held_at_close, carried)
