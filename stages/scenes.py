"""DVC stage `scenes`: data/objects/ -> data/scenes/ (SAPIEN stacked scenes: RGB, depth,
instances, annotations with poses, visibility and support/occlusion relations, and a
YOLO segmentation dataset), reports/scenes.json and example images in reports/scenes/."""

from pathlib import Path

from pipeline.io import atomic_directory, atomic_write_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.vision.catalogue import read_catalogue
from pipeline.vision.scene_flow import scenes_flow, write_examples


def main() -> None:
    params = load_params()
    p, paths = params.scenes, params.paths
    with atomic_directory(paths.scenes) as tmp, atomic_directory(paths.scene_examples) as examples:
        result = scenes_flow(paths.objects, p, params.seed, str(tmp), params.parallel)
        write_examples(tmp, result.plans, read_catalogue(paths.objects), p.enhanced_examples, Path(examples))
    atomic_write_json(paths.scenes_report, result.summary)


if __name__ == "__main__":
    run_stage(main)
