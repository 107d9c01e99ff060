"""The procedural 3D model of every graspable part and tool, chosen from its graph name.

``build_shape(name, kind)`` matches the name against :data:`RULES` (first match wins) and
returns a :class:`Shape`: convex pieces in millimetres (see ``primitives``), the shape
family that was used and a material. Sizes come from the name where it carries them
(``O-Ring_12x2``: 12 mm inside diameter, 2 mm cord; ``Cap_Screw_M8x30``; ``Hex_Key_5``;
``Open-End_Wrench_17``) and otherwise from typical sizes of that kind of hydraulic-valve
part. A tool no rule knows gets a handled bar; a part no rule knows is an error
(:class:`ShapeRuleError`): a guessed shape would train the detector on a part it will never
see, so :data:`RULES` gets a row for it.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pipeline.errors import AssemMateError
from pipeline.vision import primitives as p
from pipeline.vision.primitives import Pieces

# Base colour (linear RGB) and density (kg/m^3) of each material.
MATERIALS: dict[str, tuple[tuple[float, float, float], float]] = {
    "steel": ((0.62, 0.63, 0.66), 7850.0),
    "dark_steel": ((0.22, 0.22, 0.24), 7850.0),
    "brass": ((0.78, 0.60, 0.25), 8500.0),
    "rubber": ((0.05, 0.05, 0.05), 1200.0),
    "ptfe": ((0.90, 0.88, 0.80), 2200.0),
    "aluminium": ((0.80, 0.82, 0.85), 2700.0),
    "red_plastic": ((0.75, 0.10, 0.08), 1100.0),
    "blue_plastic": ((0.10, 0.25, 0.70), 1100.0),
    "green_plastic": ((0.15, 0.55, 0.20), 1100.0),
    "glass": ((0.70, 0.85, 0.90), 2500.0),
    "lead": ((0.45, 0.45, 0.50), 11300.0),
    "graphite": ((0.12, 0.12, 0.14), 2200.0),
}


@dataclass(frozen=True)
class Shape:
    """A part or tool model: convex ``pieces`` in mm, the ``family`` rule that built it."""

    family: str
    material: str
    pieces: Pieces


def _numbers(name: str) -> list[float]:
    """The numbers in a name: ``Cap_Screw_M8x30`` -> [8, 30]; ``G1/4`` -> [0.25]."""
    fractions = [int(a) / int(b) for a, b in re.findall(r"(\d+)/(\d+)", name)]
    if fractions:
        return fractions
    return [float(x) for x in re.findall(r"\d+(?:\.\d+)?", name)]


def _first(name: str, default: float, low: float, high: float) -> float:
    values = _numbers(name)
    return float(np.clip(values[0], low, high)) if values else default


# --- parts ---------------------------------------------------------------------------

def o_ring(name: str) -> Pieces:
    values = _numbers(name)
    inside, cord = (values[0], values[1]) if len(values) >= 2 else (16.0, 2.0)
    return p.torus(major=(inside + cord) / 2, minor=cord / 2)


def backup_ring(name: str) -> Pieces:
    inside = _first(name, 14.0, 6, 40)
    return p.ring(inside / 2, inside / 2 + 1.8, 1.4)


def retaining_ring(name: str) -> Pieces:
    inside = _first(name, 12.0, 6, 40)
    return p.ring(inside / 2, inside / 2 + 1.6, 1.0, arc=1.75 * np.pi, sectors=10)


def washer(name: str) -> Pieces:
    bore = _first(name, 8.0, 3, 30)
    return p.ring(bore / 2 + 0.2, bore + 1.5, 1.6)


def gasket(name: str) -> Pieces:
    return p.ring(10.0, 19.0, 1.5, sectors=16)


def disc(name: str) -> Pieces:
    return p.cylinder(_first(name, 24.0, 8, 40) / 2 + 4, 1.5)


def plate(name: str) -> Pieces:
    """A round plate with a centre bore (diaphragm plate, cover plate, valve disc)."""
    size = _first(name, 26.0, 8, 40)
    return p.ring(3.0, size / 2 + 6, 3.0, sectors=12)


def spring(name: str) -> Pieces:
    size = _first(name, 12.0, 6, 24)
    return p.helix(coil_radius=size / 2, wire_radius=max(0.8, size / 14), length=2.5 * size, turns=6)


def nut(name: str) -> Pieces:
    thread = _first(name, 12.0, 4, 30)
    return p.ring(thread / 2, 0.75 * thread + 1, 0.55 * thread, outer_sides=6, sectors=6)


def cap_nut(name: str) -> Pieces:
    thread = _first(name, 10.0, 4, 30)
    across = 1.5 * thread + 2
    return p.prism(6, across, 0.6 * thread) + p.frustum(0.45 * across, 0.2 * across, 0.45 * thread, z0=0.6 * thread)


def ball(name: str) -> Pieces:
    return p.sphere(_first(name, 8.0, 4, 20) / 2)


def sleeve(name: str) -> Pieces:
    """Two hollow cylinders of different outside diameter stacked (a stepped bush)."""
    bore = _first(name, 10.0, 6, 30)
    return (p.ring(bore / 2, bore / 2 + 4, 0.9 * bore, sectors=10)
            + p.ring(bore / 2, bore / 2 + 2, 0.9 * bore, z0=0.9 * bore, sectors=10))


def seat(name: str) -> Pieces:
    """A valve seat: a flat collar over a shorter, narrower spigot, both bored."""
    bore = _first(name, 10.0, 6, 30)
    return (p.ring(bore / 4, bore / 2 + 5, 3.0, sectors=10)
            + p.ring(bore / 4, bore / 2 + 2.5, 4.0, z0=3.0, sectors=10))


def screw(name: str) -> Pieces:
    """A socket-head cap screw: cylinder head over a thread shank."""
    values = _numbers(name)
    thread, length = (values[0], values[1]) if len(values) >= 2 else (_first(name, 8.0, 3, 16), 30.0)
    return p.cylinder(thread / 2, length) + p.cylinder(0.75 * thread, thread, z0=length)


def plug(name: str) -> Pieces:
    """A plug screw or end plug: hex collar over a short thread."""
    thread = 10.0 if "/" in name else _first(name, 10.0, 4, 24)
    return p.cylinder(thread / 2, 0.9 * thread) + p.prism(6, 1.4 * thread, 0.5 * thread, z0=0.9 * thread)


def adjusting_screw(name: str) -> Pieces:
    thread = _first(name, 12.0, 4, 24)
    return p.cylinder(thread / 2, 3.5 * thread) + p.frustum(thread / 4, thread / 2, thread / 2, z0=-thread / 2)


def body(name: str) -> Pieces:
    """A valve body: a block with a through bore (four slabs round a square hole)."""
    w, h, bore = 46.0, 40.0, 14.0
    side = (w - bore) / 2
    return (p.box((w, side, h), (0, (bore + side) / 2, h / 2)) + p.box((w, side, h), (0, -(bore + side) / 2, h / 2))
            + p.box((w, bore, side), (0, 0, side / 2)) + p.box((w, bore, side), (0, 0, h - side / 2)))


def housing(name: str) -> Pieces:
    """A spring or pilot housing, bonnet or cartridge body: a hex collar on a hollow tube."""
    size = _first(name, 16.0, 6, 32)
    return (p.ring(size / 2 - 1, size / 2 + 3, 1.8 * size, sectors=10)
            + p.ring(size / 2 - 1, size / 2 + 7, 0.5 * size, z0=1.8 * size, outer_sides=6, sectors=6))


def cover(name: str) -> Pieces:
    """A flanged cover: a wide flange with a round boss."""
    return p.cylinder(24.0, 5.0) + p.cylinder(13.0, 9.0, z0=5.0)


def cup(name: str) -> Pieces:
    """A protective or spring cap, retainer or seat: a short cup (bottom disc + wall)."""
    size = _first(name, 14.0, 6, 30)
    return p.cylinder(size / 2 + 2, 1.5) + p.ring(size / 2, size / 2 + 2, 0.6 * size, z0=1.5, sectors=10)


def poppet(name: str) -> Pieces:
    """A poppet or cone: a cylinder ending in a cone."""
    size = _first(name, 10.0, 6, 20)
    return p.cylinder(size / 2, 1.6 * size) + p.frustum(size / 2, size / 6, 0.8 * size, z0=1.6 * size)


def piston(name: str) -> Pieces:
    size = _first(name, 14.0, 6, 24)
    return p.cylinder(size / 2, 1.2 * size) + p.cylinder(size / 4, 1.0 * size, z0=1.2 * size)


def spool(name: str) -> Pieces:
    """A spool: three lands joined by narrower necks."""
    size = _first(name, 10.0, 6, 20)
    pieces: Pieces = []
    z = 0.0
    land, neck = (size / 2, size), (size / 4, size * 0.8)
    for radius, length in [land, neck, land, neck, land]:
        pieces += p.cylinder(radius, length, z0=z)
        z += length
    return pieces


def pin(name: str) -> Pieces:
    values = _numbers(name)
    diameter, length = (values[0], values[1]) if len(values) >= 2 else (_first(name, 6.0, 3, 12), 28.0)
    return p.cylinder(diameter / 2, length)


def spindle(name: str) -> Pieces:
    return p.cylinder(4.0, 60.0) + p.cylinder(7.0, 6.0, z0=20.0)


def lever(name: str) -> Pieces:
    return p.box((70.0, 12.0, 6.0), (0, 0, 3.0)) + p.cylinder(8.0, 10.0, z0=0.0)


def seal(name: str) -> Pieces:
    return p.cylinder(5.0, 3.0)


# --- tools -----------------------------------------------------------------------------

def open_end_wrench(name: str) -> Pieces:
    """A handle bar with an open jaw: two prongs and a web at one end."""
    size = _first(name, 17.0, 8, 46)
    length, jaw = 5 * size + 80, size + 10
    thick = max(4.0, size / 4)
    prong = (jaw * 0.6, (jaw - size) / 2, thick)
    offset = (size + (jaw - size) / 2) / 2      # prong centre off the axis
    return (p.box((length, 0.6 * size, thick), (length / 2, 0, thick / 2))
            + p.box(prong, (length + jaw * 0.3, offset, thick / 2))
            + p.box(prong, (length + jaw * 0.3, -offset, thick / 2)))


def crowfoot(name: str) -> Pieces:
    size = _first(name, 19.0, 8, 46)
    thick = 8.0
    return (p.ring(size / 2, size / 2 + 5, thick, sectors=9, arc=1.5 * np.pi)
            + p.box((1.4 * size, 0.8 * size, thick), (-1.1 * size, 0, thick / 2)))


def hex_key(name: str) -> Pieces:
    """An L-shaped hex key: a long and a short hexagonal bar."""
    size = _first(name, 5.0, 2, 14)
    long_arm, short_arm = 12 * size + 30, 4 * size + 10
    return (p.moved(p.prism(6, size, long_arm), (0, 0, size / 2), rotate_to_x=True)
            + p.moved(p.prism(6, size, short_arm), (-size / 2, 0, 0)))


def socket(name: str) -> Pieces:
    size = _first(name, 19.0, 8, 46)
    return (p.ring(size / 2, size / 2 + 3.5, 1.1 * size, outer_sides=0, sectors=12)
            + p.ring(5.0, size / 2 + 3.5, 6.0, z0=1.1 * size, sectors=8))


def bit(name: str) -> Pieces:
    size = _first(name, 5.0, 2, 14)
    return p.prism(6, size, 4 * size + 10)


def bit_socket(name: str) -> Pieces:
    size = _first(name, 6.0, 2, 14)
    return p.cylinder(size + 4, 20.0) + p.prism(6, size, 12.0, z0=20.0)


def torque_wrench(name: str) -> Pieces:
    length = 260.0
    return (p.moved(p.cylinder(11.0, length), (0, 0, 11.0), rotate_to_x=True)
            + p.box((30.0, 26.0, 16.0), (length + 15, 0, 8.0)))


def screwdriver(name: str) -> Pieces:
    return (p.moved(p.cylinder(15.0, 100.0), (0, 0, 15.0), rotate_to_x=True)
            + p.moved(p.cylinder(3.0, 80.0), (100.0, 0, 15.0), rotate_to_x=True))


def mallet(name: str) -> Pieces:
    return (p.moved(p.cylinder(9.0, 200.0), (0, 0, 16.0), rotate_to_x=True)
            + p.moved(p.cylinder(16.0, 75.0), (200.0, -37.5, 16.0 - 0.0), rotate_to_x=False))


def pliers(name: str) -> Pieces:
    """Two crossed arms (handles apart, jaws together)."""
    arms: Pieces = []
    for sign in (1, -1):
        arms += p.rod((0, 0, 5), (150, sign * 28, 5), 5.0)
    return arms + p.box((40.0, 14.0, 8.0), (-18.0, 0, 5.0))


def tweezers(name: str) -> Pieces:
    return p.rod((0, 0, 1.5), (120, 7, 1.5), 1.6) + p.rod((0, 0, 1.5), (120, -7, 1.5), 1.6)


def feeler_gauge(name: str) -> Pieces:
    return p.box((90.0, 14.0, 8.0), (45.0, 0, 4.0)) + p.box((80.0, 12.0, 1.0), (130.0, 0, 0.5))


def depth_gauge(name: str) -> Pieces:
    return p.box((80.0, 12.0, 8.0), (0, 0, 4.0)) + p.box((8.0, 110.0, 6.0), (0, 61.0, 3.0))


def thermometer(name: str) -> Pieces:
    return p.moved(p.cylinder(4.0, 130.0), (0, 0, 14.0), rotate_to_x=True) + p.cylinder(14.0, 22.0, z0=0.0)


def beaker(name: str) -> Pieces:
    volume = _first(name, 250.0, 50, 1000)
    radius = (volume * 1000 / (2.8 * np.pi)) ** (1 / 3)   # height = 2.8 x radius
    return p.cylinder(radius, 2.0) + p.ring(radius - 1.5, radius, 2.8 * radius, z0=2.0, sectors=16)


def brush(name: str) -> Pieces:
    return p.moved(p.cylinder(5.0, 140.0), (0, 0, 6.0), rotate_to_x=True) + p.box((26.0, 20.0, 12.0), (152.0, 0, 6.0))


def pick(name: str) -> Pieces:
    return p.moved(p.cylinder(6.0, 90.0), (0, 0, 6.0), rotate_to_x=True) + p.rod((90, 0, 6), (140, 0, 6), 1.2)


def marker(name: str) -> Pieces:
    return (p.moved(p.cylinder(7.0, 120.0), (0, 0, 7.0), rotate_to_x=True)
            + p.moved(p.cylinder(7.8, 30.0), (110, 0, 7.0), rotate_to_x=True))


def mandrel(name: str) -> Pieces:
    """A press mandrel or seat press tool: a handle on a stepped pilot."""
    return p.cylinder(14.0, 70.0) + p.cylinder(9.0, 15.0, z0=70.0) + p.cylinder(5.0, 15.0, z0=85.0)


def ring_wrench(name: str) -> Pieces:
    return p.box((120.0, 16.0, 6.0), (60.0, 0, 3.0)) + p.ring(9.0, 17.0, 6.0, z0=0.0, sectors=8)


def bar_tool(name: str) -> Pieces:
    return p.box((120.0, 16.0, 10.0), (60.0, 0, 5.0)) + p.box((30.0, 24.0, 14.0), (135.0, 0, 7.0))


def round_part(name: str) -> Pieces:
    size = _first(name, 14.0, 6, 30)
    return p.cylinder(size / 2, size) + p.cylinder(size / 3, 0.8 * size, z0=size)


Builder = Callable[[str], Pieces]

# (pattern on the lower-case name, family, material, builder); the first match wins.
RULES: list[tuple[str, str, str, Builder]] = [
    (r"o-ring_pick", "pick", "red_plastic", pick),
    (r"o-ring", "o_ring", "rubber", o_ring),
    (r"back-?up_ring", "backup_ring", "ptfe", backup_ring),
    (r"retaining_ring|circlip$", "retaining_ring", "dark_steel", retaining_ring),
    (r"circlip_pliers|seal_pliers|pliers", "pliers", "red_plastic", pliers),
    (r"washer|bonded_seal", "washer", "steel", washer),
    (r"graphite_gasket", "gasket", "graphite", gasket),
    (r"gasket", "gasket", "ptfe", gasket),
    (r"^diaphragm$", "disc", "rubber", disc),
    (r"diaphragm_plate|cover_plate|valve_disc", "plate", "steel", plate),
    (r"spring_(seat|cap|retainer|guide)", "cup", "steel", cup),
    (r"spring_(housing|bonnet)", "housing", "aluminium", housing),
    (r"spring(_\d+)?$", "spring", "steel", spring),
    (r"cap_nut", "cap_nut", "steel", cap_nut),
    (r"nut", "nut", "steel", nut),
    (r"steel_ball", "ball", "steel", ball),
    (r"_seat(_\d+)?$|seat_ring$", "seat", "brass", seat),
    (r"sleeve_press_mandrel|seat_press|press_mandrel|insertion_mandrel", "mandrel", "aluminium", mandrel),
    (r"sleeve|bush", "sleeve", "brass", sleeve),
    (r"cap_screw|socket_head_screw", "screw", "dark_steel", screw),
    (r"adjusting_screw", "adjusting_screw", "steel", adjusting_screw),
    (r"plug", "plug", "steel", plug),
    (r"valve_body", "body", "aluminium", body),
    (r"housing|bonnet|cartridge_body", "housing", "steel", housing),
    (r"cover", "cover", "aluminium", cover),
    (r"cap$|cap_\d+$", "cup", "blue_plastic", cup),
    (r"poppet|cone", "poppet", "steel", poppet),
    (r"piston", "piston", "steel", piston),
    (r"spool", "spool", "steel", spool),
    (r"pin", "pin", "steel", pin),
    (r"spindle", "spindle", "steel", spindle),
    (r"lever", "lever", "steel", lever),
    (r"lead_seal$", "seal", "lead", seal),
    (r"open-end_wrench", "open_end_wrench", "steel", open_end_wrench),
    (r"crowfoot", "crowfoot", "steel", crowfoot),
    (r"seat_ring_wrench|ring_wrench", "ring_wrench", "steel", ring_wrench),
    (r"hex_key", "hex_key", "dark_steel", hex_key),
    (r"hex_bit_socket", "bit_socket", "steel", bit_socket),
    (r"socket", "socket", "steel", socket),
    (r"hex_bit", "bit", "dark_steel", bit),
    (r"torque_wrench", "torque_wrench", "steel", torque_wrench),
    (r"screwdriver", "screwdriver", "blue_plastic", screwdriver),
    (r"mallet", "mallet", "red_plastic", mallet),
    (r"tweezers", "tweezers", "steel", tweezers),
    (r"feeler_gauge", "feeler_gauge", "steel", feeler_gauge),
    (r"depth_gauge", "depth_gauge", "steel", depth_gauge),
    (r"thermometer", "thermometer", "green_plastic", thermometer),
    (r"beaker", "beaker", "glass", beaker),
    (r"brush", "brush", "red_plastic", brush),
    (r"marker", "marker", "green_plastic", marker),
]


class ShapeRuleError(AssemMateError):
    """A graspable part whose name no shape rule matches."""


def build_shape(name: str, kind: str, products: tuple[str, ...] = ()) -> Shape:
    """The model of the graph entity ``name`` of type ``kind`` (``part`` or ``tool``), used by
    ``products`` (named in the error of a part no rule matches)."""
    key = name.lower()
    for pattern, family, material, builder in RULES:
        if re.search(pattern, key):
            return Shape(family, material, builder(name))
    if kind == "tool":
        return Shape("bar_tool", "blue_plastic", bar_tool(name))
    used_by = f" of {', '.join(products)}" if products else ""
    raise ShapeRuleError(f"part {name!r}{used_by} matches no shape rule: add a (pattern, family, material, "
                         f"builder) row for it to RULES in pipeline/vision/shapes.py (round_part is the generic "
                         f"stepped round part)")
