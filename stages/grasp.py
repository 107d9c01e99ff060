"""DVC stage `grasp`: QA answers on the held-out products (reports/predictions/test.json)
-> grasp plans run by a Panda in ManiSkill on the scenes stage's held-out scenes, with the
detector of models/detector or ground-truth masks, under the physical and the perfect-grasp
executor, every test-scene class alone in the tray, and free objects of the test scenes
picked once in their scene -> reports/grasp_metrics.json (OPR, decision OPR, steps, grasp
and target success with 95 % intervals and a failure tally per planner, perception,
executor and case kind; success per grasp family; the isolated and in-clutter grasp
benchmarks) and reports/grasp/ (every episode's record and frame strips of a few)."""

from pathlib import Path

from pipeline.grasping.grasp_flow import grasp_flow
from pipeline.io import atomic_directory, atomic_write_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params


def main() -> None:
    params = load_params()
    paths = params.paths
    with atomic_directory(paths.grasp_episodes) as out:
        result = grasp_flow(paths.objects, paths.scenes, paths.prediction_file("test"), paths.detector, params.scenes,
                            params.grasp, params.seed, str(out), params.parallel)
        atomic_write_json(Path(out) / "episodes.json", result.episodes)
    atomic_write_json(paths.grasp_metrics, result.metrics)


if __name__ == "__main__":
    run_stage(main)
