"""The procedural object models: one per graspable graph entity, physics-ready."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from pipeline.io import atomic_directory
from pipeline.vision import objects
from pipeline.vision.catalogue import CatalogueError, graspable_objects, read_catalogue
from pipeline.vision.objects import read_pieces
from pipeline.vision.shapes import ShapeRuleError, build_shape


def test_every_graspable_part_and_tool_of_the_graphs_has_a_mesh(corpus_graphs, objects_dir):
    classes = read_catalogue(objects_dir)
    wanted = graspable_objects(corpus_graphs)
    assert [c.name for c in classes] == sorted(wanted)          # class name = entity name, sorted ids
    assert [c.id for c in classes] == list(range(len(classes)))
    for c in classes:
        assert c.kind == wanted[c.name][0] and c.kind in ("part", "tool")
        assert (objects_dir / c.visual_mesh).stat().st_size > 0
        assert 1.0 <= max(c.size_mm) <= 400.0, (c.name, c.size_mm)   # plausible millimetre sizes
        assert c.mass_kg > 0


def _group_faces(path):
    """Each named group of an OBJ file as its own mesh, faces as written."""
    vertices, groups = [], []
    for line in path.read_text().splitlines():
        if line.startswith("o "):
            groups.append([])
        elif line.startswith("v "):
            vertices.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            groups[-1].append([int(x.split("/")[0]) - 1 for x in line.split()[1:4]])
    return [trimesh.Trimesh(np.array(vertices), np.array(faces)) for faces in groups]


@pytest.mark.sim   # SAPIEN (~9 s)
def test_collision_meshes_are_convex_decompositions_and_visuals_watertight(objects_dir):
    import sapien

    for c in read_catalogue(objects_dir):
        # the convex shapes SAPIEN makes of the file (what the scenes and grasp stages load)
        shapes = sapien.physx.PhysxCollisionShapeConvexMesh.load_multiple(
            str(objects_dir / c.collision_mesh), [1, 1, 1], sapien.physx.get_default_material())
        groups = (objects_dir / c.collision_mesh).read_text().count("\no piece_")
        assert len(shapes) == groups >= 1, c.name
        pieces = [trimesh.convex.convex_hull(v) for v in read_pieces(objects_dir / c.collision_mesh)]
        assert len(pieces) == groups
        faces = _group_faces(objects_dir / c.collision_mesh)
        for piece, hull in zip(faces, pieces, strict=True):
            # watertight, and convex: the piece fills its own convex hull
            assert piece.is_watertight and piece.volume > 0, c.name
            assert piece.volume == pytest.approx(hull.volume, rel=1e-6), c.name
        visual = trimesh.load(objects_dir / c.visual_mesh, force="mesh")
        assert np.allclose(visual.extents, trimesh.util.concatenate(pieces).extents, atol=1e-5), c.name


@pytest.mark.parametrize("name, kind, family", [
    ("Compression_Spring", "part", "spring"), ("Pilot_Spring_12", "part", "spring"),
    ("Spring_Seat", "part", "cup"), ("O-Ring_12x2", "part", "o_ring"), ("Locknut_M12x1", "part", "nut"),
    ("Steel_Ball", "part", "ball"), ("Valve_Seat", "part", "seat"), ("Guide_Sleeve", "part", "sleeve"),
    ("Cap_Screw_M8x30", "part", "screw"), ("Valve_Body", "part", "body"), ("Hex_Key_5", "tool", "hex_key"),
    ("Open-End_Wrench_17", "tool", "open_end_wrench"), ("Beaker_250_ml", "tool", "beaker"),
    ("O-Ring_Pick", "tool", "pick"), ("Gadget", "tool", "bar_tool"),
])
def test_shape_family_reads_as_the_object(name, kind, family):
    assert build_shape(name, kind).family == family


def test_a_part_no_rule_knows_is_named_with_its_product_and_nothing_is_written(tmp_path, monkeypatch):
    monkeypatch.setattr(objects, "graspable_objects", lambda graphs: {
        "Beaker_250_ml": ("tool", ("CV01S",)), "Flux_Capacitor": ("part", ("CV99X", "CV98X"))})
    with pytest.raises(ShapeRuleError) as e, atomic_directory(tmp_path / "objects") as tmp:
        objects.build_objects([], tmp)
    assert str(e.value) == ("part 'Flux_Capacitor' of CV99X, CV98X matches no shape rule: add a (pattern, family, "
                            "material, builder) row for it to RULES in pipeline/vision/shapes.py (round_part is "
                            "the generic stepped round part)")
    assert list(tmp_path.iterdir()) == []


def test_sizes_come_from_the_name():
    ring = trimesh.util.concatenate(build_shape("O-Ring_12x2", "part").pieces)
    assert ring.extents[0] == pytest.approx(12 + 2 * 2, abs=0.3)     # outside diameter = inside + 2 cords
    assert ring.extents[2] == pytest.approx(2, abs=0.2)
    screw = trimesh.util.concatenate(build_shape("Cap_Screw_M8x30", "part").pieces)
    assert screw.extents[2] == pytest.approx(30 + 8, abs=0.5)       # shank + head
    small, large = (trimesh.util.concatenate(build_shape(f"Hex_Key_{n}", "tool").pieces).extents[0] for n in (3, 6))
    assert large > small


def test_a_broken_catalogue_is_a_clear_error(objects_dir, tmp_path):
    (tmp_path / "catalogue.json").write_text('{"classes": [{"id": 3}]}')
    with pytest.raises(CatalogueError, match="catalogue.json"):
        read_catalogue(tmp_path)
    with pytest.raises(CatalogueError, match="not found"):
        read_catalogue(tmp_path / "nowhere")
