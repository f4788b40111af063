"""The condition model of returned parts: what is missing, broken, dented or left on a core.

A returned starter ("core") is drawn as a list of defects, each switched on independently with
the probability of :data:`DEFECT_TABLE` and then given its size and place from the same seeded
generator. The probabilities are assumptions, not measured field rates (no such data is in this
project): they are set so that each defect appears on roughly 1 part in 10 to 1 in 3 of a
returns set, often enough to test on; about 15 % of returned parts then come back intact.

Defects that cannot coexist are resolved in table order: a missing solenoid takes its terminals
with it, and nothing is broken off, dented on or attached to a part that is missing.

All positions are in the motor frame ``M`` [mm], angles [deg] about the x axis from +y toward
+z, before the overall scale. :mod:`motorgen.damage` turns each defect into geometry.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from motorgen.families import FAMILIES, Anchors
from motorgen.params import MotorParams
from motorgen.parts._layout import layout

MISSABLE: tuple[str, ...] = ("solenoid", "pinion", "terminals", "through_bolts", "ear")
# what goes missing with a component: the terminals sit on the solenoid cap
MISSING_WITH: dict[str, tuple[str, ...]] = {"solenoid": ("terminals",)}


@dataclass(frozen=True)
class Missing:
    """A component that did not come back (its facets are absent)."""

    component: str

    @property
    def tag(self) -> str:
        return f"missing:{self.component}"


@dataclass(frozen=True)
class BrokenFlange:
    """A segment of the mounting flange broken off along a straight chord.

    Attributes:
        direction_deg: Normal of the chord, seen from the flange centre.
        chord_mm: Distance of the chord from the flange centre; everything beyond is gone.
    """

    direction_deg: float
    chord_mm: float
    tag = "broken:flange"


@dataclass(frozen=True)
class SnappedEar:
    """The mounting ear snapped off along a slanted line.

    Attributes:
        stub_mm: How far the stump still reaches past the yoke surface.
        tilt_deg: Slant of the fracture line about z.
    """

    stub_mm: float
    tilt_deg: float
    tag = "broken:ear"


@dataclass(frozen=True)
class ChippedNose:
    """A chip out of the lip at the nose mouth.

    Attributes:
        angle_deg: Where on the lip, about the nose axis.
        radius_mm: Radius of the (spherical) chip.
    """

    angle_deg: float
    radius_mm: float
    tag = "broken:nose"


@dataclass(frozen=True)
class Dent:
    """A shallow spherical dent in a round surface.

    Attributes:
        component: ``housing`` or ``solenoid``.
        x_mm: Axial position of its centre.
        angle_deg: Where about the component's axis.
        radius_mm: Radius of the denting sphere.
        depth_mm: How deep it goes below the surface.
    """

    component: str
    x_mm: float
    angle_deg: float
    radius_mm: float
    depth_mm: float
    tag = "dent"


@dataclass(frozen=True)
class Gouge:
    """A scrape: a capsule dragged along a round surface.

    Attributes:
        component: ``housing`` or ``solenoid``.
        x_mm: Axial position of its centre.
        angle_deg: Where about the component's axis.
        length_mm: Length of the scrape.
        width_mm: Width of the capsule.
        depth_mm: Depth below the surface at its middle.
        heading_deg: Direction on the surface: 0 along the axis, 90 around it.
    """

    component: str
    x_mm: float
    angle_deg: float
    length_mm: float
    width_mm: float
    depth_mm: float
    heading_deg: float
    tag = "gouge"


@dataclass(frozen=True)
class Bracket:
    """A left-over L-bracket strapped across the end cap under a through-bolt head.

    Attributes:
        direction_deg: Direction of the strap from the motor axis.
        reach_mm: How far the strap reaches past the end-cap rim.
        leg_mm: Length of the leg bent forward (+x) at its end.
        width_mm: Strap width.
        thickness_mm: Sheet thickness.
    """

    direction_deg: float
    reach_mm: float
    leg_mm: float
    width_mm: float
    thickness_mm: float
    tag = "attachment:bracket"


@dataclass(frozen=True)
class CableStub:
    """A cut battery cable still on a main terminal: a ring lug and a stub of insulated cable.

    Attributes:
        terminal: Which main terminal (0 or 1).
        direction_deg: Direction the cable leaves the stud in the (y, z) plane.
        length_mm: Length of the stub.
        diameter_mm: Outer diameter of the insulation.
    """

    terminal: int
    direction_deg: float
    length_mm: float
    diameter_mm: float
    tag = "attachment:cable"


Defect = Missing | BrokenFlange | SnappedEar | ChippedNose | Dent | Gouge | Bracket | CableStub


class Context(NamedTuple):
    """What a defect draw may look at: the motor, its family's anchors and what was drawn."""

    params: MotorParams
    anchors: Anchors
    drawn: tuple[Defect, ...]

    def missing(self, component: str) -> bool:
        return any(isinstance(d, Missing) and d.component == component for d in self.drawn)


def _u(rng: np.random.Generator, lo: float, hi: float, step: float = 0.1) -> float:
    """Uniform in [lo, hi], snapped to ``step`` so the values stay readable."""
    return round(round(float(rng.uniform(lo, hi)) / step) * step, 6)


def _arc(rng: np.random.Generator, arcs: tuple[tuple[float, float], ...]) -> float:
    """A direction drawn uniformly over a union of arcs [deg], in [0, 360)."""
    lengths = np.array([hi - lo for lo, hi in arcs])
    t = float(rng.uniform(0.0, lengths.sum()))
    for (lo, _), length in zip(arcs, lengths, strict=True):
        if t <= length:
            return round((lo + t) % 360.0, 1)
        t -= length
    return round(arcs[-1][1] % 360.0, 1)


def _missing(component: str) -> Callable[[np.random.Generator, Context], list[Defect]]:
    def draw(rng: np.random.Generator, ctx: Context) -> list[Defect]:
        if ctx.missing(component):
            return []
        gone: list[Defect] = [Missing(component)]
        gone += [Missing(c) for c in MISSING_WITH.get(component, ()) if not ctx.missing(c)]
        return gone

    return draw


def _broken_flange(rng: np.random.Generator, ctx: Context) -> list[Defect]:
    """A chord beyond the yoke that keeps every mounting hole whole (in or out, never cut)."""
    p = ctx.params
    lo, hi = p.housing_diameter / 2 + 3.0, p.flange_diameter / 2 - 8.0  # a piece >= 8 mm deep
    r_hole = p.flange_hole_diameter / 2 + 1.5
    for _ in range(16):
        direction = _arc(rng, (ctx.anchors.flange_break_arc,))
        chord = _u(rng, lo, hi)
        n = (math.cos(math.radians(direction)), math.sin(math.radians(direction)))
        if all(abs(y * n[0] + z * n[1] - chord) >= r_hole for y, z in ctx.anchors.flange_holes_yz):
            return [BrokenFlange(direction, chord)]
    return []


def _snapped_ear(rng: np.random.Generator, ctx: Context) -> list[Defect]:
    if ctx.missing("ear"):
        return []
    return [SnappedEar(_u(rng, 3.0, 0.6 * ctx.params.ear_length), _u(rng, -20.0, 20.0))]


def _chipped_nose(rng: np.random.Generator, ctx: Context) -> list[Defect]:
    return [ChippedNose(_u(rng, 0.0, 360.0), _u(rng, 3.0, 6.0))]


def _surface_spot(rng: np.random.Generator, ctx: Context, component: str) -> tuple[float, float]:
    """(x [mm], angle [deg]) of a spot on the yoke or the solenoid can, clear of its neighbours."""
    p, lay = ctx.params, layout(ctx.params)
    if component == "housing":
        return _u(rng, 12.0, p.housing_length - 12.0), _arc(rng, ctx.anchors.housing_dent_arcs)
    out = ctx.anchors.solenoid_outward_deg
    return _u(rng, lay.x_solenoid_rear + 8.0, lay.x_yoke_front - 8.0), _arc(
        rng, ((out - 60.0, out + 60.0),)
    )


def _round_target(rng: np.random.Generator, ctx: Context) -> str:
    solenoid = not ctx.missing("solenoid") and rng.random() < 0.3
    return "solenoid" if solenoid else "housing"


def _dents(rng: np.random.Generator, ctx: Context) -> list[Defect]:
    dents: list[Defect] = []
    for _ in range(int(rng.integers(1, 4))):
        component = _round_target(rng, ctx)
        x, angle = _surface_spot(rng, ctx, component)
        dents.append(Dent(component, x, angle, _u(rng, 8.0, 25.0), _u(rng, 1.0, 3.0)))
    return dents


def _gouges(rng: np.random.Generator, ctx: Context) -> list[Defect]:
    gouges: list[Defect] = []
    for _ in range(int(rng.integers(1, 3))):
        component = _round_target(rng, ctx)
        x, angle = _surface_spot(rng, ctx, component)
        gouges.append(
            Gouge(
                component,
                x,
                angle,
                _u(rng, 15.0, 40.0),
                _u(rng, 2.0, 5.0),
                _u(rng, 0.5, 1.5),
                _u(rng, -30.0, 30.0, 1.0),
            )
        )
    return gouges


def _bracket(rng: np.random.Generator, ctx: Context) -> list[Defect]:
    if ctx.missing("through_bolts"):
        return []  # nothing left to hold it
    p = ctx.params
    thickness = _u(rng, 3.0, 5.0)
    rim_gap = p.housing_diameter / 2 * (1 - p.end_cap_ratio)
    reach_lo = rim_gap + thickness + 3.0  # the leg clears the yoke's seam band
    return [
        Bracket(
            _u(rng, 215.0, 265.0),
            _u(rng, reach_lo, reach_lo + 25.0),
            _u(rng, 15.0, 40.0),
            _u(rng, 14.0, 24.0),
            thickness,
        )
    ]


def _cable(rng: np.random.Generator, ctx: Context) -> list[Defect]:
    if ctx.missing("terminals"):
        return []
    terminal = int(rng.integers(0, 2))
    direction = _arc(rng, (ctx.anchors.cable_arcs[terminal],))
    return [CableStub(terminal, direction, _u(rng, 20.0, 70.0), _u(rng, 8.0, 16.0))]


class DefectSpec(NamedTuple):
    """One row of the condition model: a tag, its probability and how it is drawn."""

    tag: str
    probability: float
    description: str
    draw: Callable[[np.random.Generator, Context], list[Defect]]


DEFECT_TABLE: tuple[DefectSpec, ...] = (
    DefectSpec(
        "missing:solenoid",
        0.08,
        "solenoid removed (its terminals go with it)",
        _missing("solenoid"),
    ),
    DefectSpec("missing:pinion", 0.12, "pinion and its shaft removed", _missing("pinion")),
    DefectSpec("missing:terminals", 0.08, "terminal studs and nuts gone", _missing("terminals")),
    DefectSpec(
        "missing:through_bolts",
        0.08,
        "through-bolts removed; their holes show",
        _missing("through_bolts"),
    ),
    DefectSpec("missing:ear", 0.05, "mounting ear missing", _missing("ear")),
    DefectSpec("broken:flange", 0.12, "a flange segment broken off along a chord", _broken_flange),
    DefectSpec("broken:ear", 0.10, "the ear snapped off, a stump left", _snapped_ear),
    DefectSpec("broken:nose", 0.15, "a chip out of the nose lip", _chipped_nose),
    DefectSpec("dent", 0.35, "1-3 dents (1-3 mm deep) in the yoke or the solenoid can", _dents),
    DefectSpec("gouge", 0.25, "1-2 scrapes (0.5-1.5 mm deep)", _gouges),
    DefectSpec("attachment:bracket", 0.10, "an L-bracket left under a through-bolt head", _bracket),
    DefectSpec(
        "attachment:cable", 0.20, "a cut cable with its ring lug on a main terminal", _cable
    ),
)


def draw_condition(
    rng: np.random.Generator, params: MotorParams, family: str
) -> tuple[Defect, ...]:
    """Draw the defects of one returned motor.

    Args:
        rng: The motor's condition stream.
        params: The motor.
        family: Its layout (a key of :data:`motorgen.families.FAMILIES`).

    Returns:
        The defects, in table order (empty: it came back intact).
    """
    drawn: tuple[Defect, ...] = ()
    anchors = FAMILIES[family].anchors(params)
    for spec in DEFECT_TABLE:
        if rng.random() < spec.probability:
            drawn += tuple(spec.draw(rng, Context(params, anchors, drawn)))
    return drawn


def condition_tags(defects: tuple[Defect, ...]) -> list[str]:
    """The manifest's ``condition`` list: each defect kind once, in table order."""
    order = {spec.tag: i for i, spec in enumerate(DEFECT_TABLE)}
    return sorted({d.tag for d in defects}, key=order.__getitem__)


__all__ = [
    "DEFECT_TABLE",
    "MISSABLE",
    "MISSING_WITH",
    "Bracket",
    "BrokenFlange",
    "CableStub",
    "ChippedNose",
    "Defect",
    "DefectSpec",
    "Dent",
    "Gouge",
    "Missing",
    "SnappedEar",
    "condition_tags",
    "draw_condition",
]
