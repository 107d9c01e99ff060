"""The grasp stage's choice lists, light enough for params loading (no ManiSkill, no numpy).

:mod:`pipeline.params.grasp` types the ``grasp`` section with them; the task and the flow
re-import them.
"""

from __future__ import annotations

ROBOTS = ("panda",)                                 # the arm shipped with ManiSkill
SIM_BACKENDS = ("physx_cpu", "physx_cuda")          # ManiSkill's CPU | GPU simulation
PERCEPTIONS = ("ground_truth", "detector")          # simulator segmentation | the trained detector
PLANNERS = ("geometric", "mllm", "oracle")          # the oracle runs with ground truth only
EXECUTORS = ("physical", "teleport")                # the arm grasps | the chosen object is removed, no grasp
ANSWERS = ("predicted", "gold")                     # what drives the robot: the QA model's | the reference
