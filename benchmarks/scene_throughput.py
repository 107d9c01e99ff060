"""Benchmark: stacked-scene synthesis rate (images a second after the shader warm-up).

Renders a scratch copy of the default profile's scenes (``-n`` scenes, the params'
views, workers and objects) into a temporary directory and prints the scenes flow's
summary. Target on 2 CPU cores: >= 2 images a second after each worker's first scene.

    .venv/bin/python benchmarks/scene_throughput.py [-n 16] [--objects data/objects]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.params import load_params  # noqa: E402
from pipeline.vision.scene_flow import scenes_flow  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-n", type=int, default=16, help="scenes to render")
    parser.add_argument("--objects", default=None, help="the objects stage's output (default: paths.objects)")
    args = parser.parse_args()
    params = load_params()
    args.objects = args.objects or params.paths.objects
    p = params.scenes.model_copy(update={"scenes": args.n})
    with tempfile.TemporaryDirectory() as out:
        result = scenes_flow(args.objects, p, params.seed, out, params.parallel)
    keys = ("scenes", "images", "workers_seen", "images_per_second", "render_s_per_image", "settle_s_mean", "seconds")
    print(json.dumps({k: result.summary[k] for k in keys}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
