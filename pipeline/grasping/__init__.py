"""The grasp stage: a ManiSkill task, perception, planners, grasp poses and execution."""
