"""The object catalogue: every graspable part and tool of the product graphs, with a class id.

Class name = entity name (``Spring_Seat``), so a QA answer names a detector class directly.
Class ids are the positions of the names in sorted order over all graphs, written once to
``data/objects/catalogue.json`` by the ``objects`` stage; every later stage reads the ids
from there, never recomputes them. A product *family* is the letter prefix of its id
(``CV01S`` and ``CV02S`` are family ``CV``): a scene holds the objects of one family.
"""

from __future__ import annotations

import json
import re
from dataclasses import asdict, dataclass
from pathlib import Path

from pipeline.errors import AssemMateError
from pipeline.graphs.graph import KnowledgeGraph

GRASPABLE = "graspable"
CATALOGUE_FILE = "catalogue.json"


class CatalogueError(AssemMateError):
    """A missing or malformed object catalogue or object mesh."""


@dataclass(frozen=True)
class ObjectClass:
    """One detector class: a graspable part or tool of the graphs.

    ``products`` lists the products whose graph uses it; ``visual_mesh`` (one mesh) and
    ``collision_mesh`` (one named group a convex piece) are files relative to the
    catalogue's directory; ``size_mm`` the model's bounding-box extents.
    """

    id: int
    name: str
    kind: str                 # part | tool
    family: str               # shape family of shapes.RULES
    material: str
    products: tuple[str, ...]
    visual_mesh: str
    collision_mesh: str
    size_mm: tuple[float, float, float]
    mass_kg: float


def product_family(product: str) -> str:
    """``CV01S`` -> ``CV``; ``HTRV16M_B0A`` -> ``HTRV``."""
    match = re.match(r"[A-Za-z]+", product)
    return match.group(0).upper() if match else product


def family_classes(classes: list[ObjectClass] | tuple[ObjectClass, ...], product: str) -> set[str]:
    """The names of the classes some product of ``product``'s family uses: what a scene
    built for ``product`` can hold (its own objects, filled up from its family's)."""
    family = product_family(product)
    return {c.name for c in classes if any(product_family(p) == family for p in c.products)}


def graspable_objects(graphs: list[KnowledgeGraph]) -> dict[str, tuple[str, tuple[str, ...]]]:
    """name -> (kind, products using it) for every entity typed ``graspable`` in ``graphs``."""
    found: dict[str, tuple[str, set[str]]] = {}
    for graph in graphs:
        for head, relation, tail in graph.triples:
            if relation == "hastype" and tail == GRASPABLE:
                kind = graph.entity_types[head]
                found.setdefault(head, (kind, set()))[1].add(graph.product)
    return {name: (kind, tuple(sorted(products))) for name, (kind, products) in sorted(found.items())}


def write_catalogue(classes: list[ObjectClass], directory: Path) -> None:
    rows = [asdict(c) for c in classes]
    (directory / CATALOGUE_FILE).write_text(json.dumps({"classes": rows}, indent=1) + "\n", encoding="utf-8")


def read_catalogue(directory: str | Path) -> list[ObjectClass]:
    """The catalogue of the ``objects`` stage, in class-id order; checks ids and mesh files."""
    path = Path(directory) / CATALOGUE_FILE
    try:
        rows = json.loads(path.read_text(encoding="utf-8"))["classes"]
        classes = [ObjectClass(**{**row, "products": tuple(row["products"]), "size_mm": tuple(row["size_mm"])})
                   for row in rows]
    except FileNotFoundError:
        raise CatalogueError(f"{path}: not found (run `dvc repro objects`)") from None
    except (ValueError, KeyError, TypeError) as e:
        raise CatalogueError(f"{path}: not a valid object catalogue: {e}") from None
    for expected, c in enumerate(classes):
        if c.id != expected:
            raise CatalogueError(f"{path}: class {c.name!r} has id {c.id}, expected {expected}")
        for mesh in (c.visual_mesh, c.collision_mesh):
            if not (Path(directory) / mesh).is_file():
                raise CatalogueError(f"{path}: mesh {mesh} of {c.name!r} is missing")
    return classes
