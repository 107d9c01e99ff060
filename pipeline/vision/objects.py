"""Stage ``objects``: the product graphs -> one mesh file per graspable part and tool.

Per class id NNN, in metres: ``NNN_collision.obj`` holds one named object group
(``o piece_K``) per convex piece, which SAPIEN and ManiSkill load as one convex collision
shape a group (``add_multiple_convex_collisions_from_file``, no decomposition needed);
``NNN_visual.obj`` is the same surface as one mesh, what the renderer draws.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from pipeline.graphs.graph import KnowledgeGraph
from pipeline.vision.catalogue import ObjectClass, graspable_objects, write_catalogue
from pipeline.vision.shapes import MATERIALS, build_shape

MM = 1e-3


def object_mesh(pieces: list[trimesh.Trimesh]) -> trimesh.Scene:
    """The pieces (mm) as one scene of named convex geometries (m)."""
    scene = trimesh.Scene()
    for k, piece in enumerate(pieces):
        piece = piece.copy()
        piece.apply_scale(MM)
        scene.add_geometry(piece, geom_name=f"piece_{k}")
    return scene


def read_pieces(path: Path) -> list[np.ndarray]:
    """The vertices (n, 3) of each named group (``o NAME``) of a collision OBJ file."""
    vertices: list[list[float]] = []
    groups: list[set[int]] = []
    for line in Path(path).read_text().splitlines():
        if line.startswith("o "):
            groups.append(set())
        elif line.startswith("v "):
            vertices.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f ") and groups:
            groups[-1].update(int(x.split("/")[0]) - 1 for x in line.split()[1:])
    table = np.asarray(vertices)
    return [table[sorted(g)] for g in groups]


def build_objects(graphs: list[KnowledgeGraph], directory: Path) -> list[ObjectClass]:
    """Write every graspable object's mesh and the catalogue into ``directory`` (exists)."""
    classes = []
    for class_id, (name, (kind, products)) in enumerate(graspable_objects(graphs).items()):
        shape = build_shape(name, kind, tuple(products))
        collision, visual = f"{class_id:03d}_collision.obj", f"{class_id:03d}_visual.obj"
        object_mesh(shape.pieces).export(directory / collision)
        whole = trimesh.util.concatenate(shape.pieces)
        in_metres = whole.copy()
        in_metres.apply_scale(MM)
        in_metres.export(directory / visual)
        volume_m3 = sum(piece.volume for piece in shape.pieces) * MM**3
        classes.append(ObjectClass(
            id=class_id, name=name, kind=kind, family=shape.family, material=shape.material,
            products=products, visual_mesh=visual, collision_mesh=collision,
            size_mm=tuple(round(float(x), 2) for x in whole.extents),
            mass_kg=round(volume_m3 * MATERIALS[shape.material][1], 6),
        ))
    write_catalogue(classes, directory)
    return classes
