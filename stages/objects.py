"""DVC stage `objects`: the product graphs -> data/objects/ (one procedural visual and
collision mesh a graspable part or tool, and catalogue.json with the class ids)."""

from pipeline.graphs.store import read_graphs
from pipeline.io import atomic_directory, atomic_write_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.vision.objects import build_objects


def main() -> None:
    paths = load_params().paths   # no knob of its own: all checked, so that a typo anywhere fails here first
    with atomic_directory(paths.objects) as tmp:
        classes = build_objects(read_graphs(paths.graphs), tmp)
    families: dict[str, int] = {}
    for c in classes:
        families[c.family] = families.get(c.family, 0) + 1
    atomic_write_json(paths.objects_report, {
        "classes": len(classes),
        "parts": sum(c.kind == "part" for c in classes),
        "tools": sum(c.kind == "tool" for c in classes),
        "shape_families": len(families),
    })


if __name__ == "__main__":
    run_stage(main)
