"""A serial chain from a URDF file: the only place URDF XML is read.

Read with lxml (the parser yourdfpy uses) directly rather than through yourdfpy: its element tree
keeps each element's line (`sourceline`), so every problem points into the URDF as FILE:LINE, and
the parser is set up safe: no entity expansion, no DTD, no network, no huge trees. Files have the
same size limit as task files (load.MAX_BYTES).

The chain runs from `base` (default: the root link, the one link that is no joint's child) to
`tip` through the joints between them: revolute, continuous and prismatic joints move; fixed
joints fold into the next joint's origin (or the tip offset). Mimic (moving), floating and planar joints
on the path are refused, as is a tip the base does not lead to.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from lxml import etree

from xjac.arrays import FloatArray
from xjac.errors import InputError, ModelError
from xjac.kinematics.spatial import NamedFrame, SpatialChain, StaticFrame, rotation
from xjac.task.load import MAX_BYTES, read_source

MOVING = ("revolute", "continuous", "prismatic")
KNOWN = (*MOVING, "fixed", "floating", "planar")
#: The largest number a URDF may give (an origin, a limit, a radius): a million metres or radians
URDF_MAGNITUDE = 1e6
#: The travel assumed for a prismatic joint without limits when bounding the reach [length].
UNLIMITED = 1e3


class ChainEndError(InputError):
    """mechanism.tip or mechanism.base names no usable end of a chain: the task's field is to blame
    (the builder marks it at the task's line); alone, it reads `URDF:1: mechanism.FIELD: problem`."""

    def __init__(self, path: Path, field: str, problem: str) -> None:
        self.field, self.problem = field, problem
        super().__init__([f"{path}:1: mechanism.{field}: {problem}"])


@dataclass(frozen=True, eq=False)
class UrdfChain:
    """The chain, its joints' position limits (n, 2) (continuous: +-inf) and velocity limits
    (n,) (inf where the URDF gives none or 0), and the robot's name."""

    chain: SpatialChain
    limits: FloatArray
    velocity: FloatArray
    robot: str
    source: bytes
    #: (n,) the radius of the collision cylinder (or capsule) of the body each joint moves (its child
    #: link and the links fixed to it), NaN where the URDF gives none
    collision_radius: FloatArray | None = None


#: A number as urdfdom reads one (C locale): ASCII digits, an optional sign, point and exponent.
#: Python's float() also takes `1_0` (10) and full-width or Arabic-Indic digits; urdfdom does not.
NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def _numbers(element: etree._Element | None, name: str, count: int, where: str, default: str) -> FloatArray:
    text = default if element is None else element.get(name, default)
    words = re.split(r"[ \t\n\r]+", text.strip(" \t\n\r"))
    if not all(NUMBER.fullmatch(word) for word in words):
        raise InputError([f"{where}: {name}: expected {count} numbers (got {text!r})"])
    values = [float(word) for word in words]
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise InputError([f"{where}: {name}: expected {count} finite numbers (got {text!r})"])
    if not all(abs(v) <= URDF_MAGNITUDE for v in values):  # a 1e11 origin was blamed on parallel axes
        raise InputError(
            [f"{where}: {name}: {text!r}: every number must be at most {URDF_MAGNITUDE:g} in size (metres, radians)"]
        )
    return np.array(values)


def rpy_matrix(rpy: FloatArray) -> FloatArray:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    roll, pitch, yaw = (float(v) for v in rpy)
    x, y, z = (np.eye(3)[k] for k in range(3))
    return rotation(z, np.array(yaw)) @ rotation(y, np.array(pitch)) @ rotation(x, np.array(roll))


def _origin(joint: etree._Element, where: str) -> FloatArray:
    element = joint.find("origin")
    transform = np.eye(4)
    transform[:3, 3] = _numbers(element, "xyz", 3, where, "0 0 0")
    transform[:3, :3] = rpy_matrix(_numbers(element, "rpy", 3, where, "0 0 0"))
    return transform


def _parse(path: Path, raw: bytes) -> etree._Element:
    if len(raw) > MAX_BYTES:
        raise InputError([f"{path}:1: (file): {len(raw)} bytes is too large for a URDF (at most {MAX_BYTES})"])
    declared = re.search(rb"<!ENTITY", raw)
    if declared is not None:  # libxml2 expands an internal entity in an attribute even so; urdfdom none
        line = raw[: declared.start()].count(b"\n") + 1
        raise InputError(
            [f"{path}:{line}: (file): an entity declaration: URDF entities are not read (urdfdom expands none)"]
        )
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        root = etree.fromstring(raw, parser)
    except etree.XMLSyntaxError as error:
        line = error.lineno or 1
        raise InputError([f"{path}:{line}: (file): not well-formed XML ({error.msg})"]) from None
    if root.tag != "robot":
        raise InputError([f"{path}:{root.sourceline}: (file): the root element is <{root.tag}>, expected <robot>"])
    return root


def _unique_names(path: Path, root: etree._Element, kind: str) -> set[str]:
    """The names of the root's `kind` elements (link or joint), each present and given once."""
    names: set[str] = set()
    for element in root.findall(kind):
        name = element.get("name")
        if not name:
            raise InputError([f"{path}:{element.sourceline}: {kind}: needs a name"])
        if name in names:
            raise InputError([f"{path}:{element.sourceline}: {kind} {name!r} is not unique (two {kind}s of one name)"])
        names.add(name)
    return names


def _joints(path: Path, root: etree._Element) -> tuple[dict[str, etree._Element], set[str]]:
    """Each joint by its child link, and every link's name; the tree refused as urdfdom (the parser
    of ROS and Pinocchio) refuses it: names missing or given twice, a joint's links absent or one."""
    links = _unique_names(path, root, "link")
    _unique_names(path, root, "joint")
    by_child: dict[str, etree._Element] = {}
    for joint in root.findall("joint"):
        where = f"{path}:{joint.sourceline}"
        label = joint.get("name")
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None or not parent.get("link") or not child.get("link"):
            raise InputError([f"{where}: joint {joint.get('name')!r}: needs <parent link=...> and <child link=...>"])
        if joint.get("type") not in KNOWN:
            raise InputError([f"{where}: joint {joint.get('name')!r}: unknown type {joint.get('type')!r}"])
        for end, what in ((parent, "parent"), (child, "child")):
            if end.get("link") not in links:
                raise InputError([f"{where}: joint {label!r}: its {what} link {end.get('link')!r} does not exist"])
        if parent.get("link") == child.get("link"):
            raise InputError([f"{where}: joint {label!r}: link {child.get('link')!r} is its own parent"])
        name = child.get("link", "")
        if name in by_child:
            raise InputError([f"{where}: link {name!r} is the child of two joints (a URDF is a tree)"])
        by_child[name] = joint
    return by_child, links


def _path_to(path: Path, by_child: dict[str, etree._Element], links: set[str], base: str | None, tip: str) -> list:
    """The joints from base to tip, base first."""
    for name, what in ((tip, "tip"), (base, "base")):
        if name is not None and name not in links:
            known = ", ".join(sorted(links)[:12])
            raise ChainEndError(path, what, f"no link named {name!r} in the URDF {str(path)!r} (links: {known})")
    chain, here, seen = [], tip, set()
    while here in by_child and here != base:
        if here in seen:
            raise InputError([f"{path}:{by_child[here].sourceline}: the joints form a loop through {here!r}"])
        seen.add(here)
        joint = by_child[here]
        chain.append(joint)
        here = joint.find("parent").get("link")
    if base is not None and here != base:
        raise ChainEndError(path, "tip", f"link {tip!r} does not lie below the base {base!r} in the URDF {str(path)!r}")
    return chain[::-1]


def _motion(joint: etree._Element, where: str, value: float) -> FloatArray:
    """The transform a revolute, continuous or prismatic joint's motion by `value` makes."""
    axis = _numbers(joint.find("axis"), "xyz", 3, where, "1 0 0")
    norm = float(np.linalg.norm(axis))
    if not norm > 1e-9:
        raise InputError([f"{where}: joint {joint.get('name')!r}: axis: must not be the zero vector"])
    out = np.eye(4)
    if joint.get("type") == "prismatic":
        out[:3, 3] = value * axis / norm
    elif joint.get("type") in ("revolute", "continuous"):
        out[:3, :3] = rotation(axis / norm, np.array(value))
    return out


class HeldJointError(InputError):
    """mechanism.joints or mechanism.hold names a joint wrongly: the task's field is to blame (the
    builder marks it at the task's line)."""

    def __init__(self, path: Path, field: tuple[str | int, ...], problem: str) -> None:
        self.field, self.problem = field, problem
        super().__init__([f"{path}:1: mechanism.{'.'.join(map(str, field))}: {problem}"])


def _held(
    path: Path, root: etree._Element, on_path: list[etree._Element], moving: list[str] | None, hold: dict[str, float]
) -> dict[str, float]:
    """Every joint held still and its value: the path's moving joints not in `moving` (at their
    `hold` value or 0), and the joints off the path that `hold` names; checked against the URDF."""
    by_name = {joint.get("name"): joint for joint in root.findall("joint")}
    path_moving = [str(j.get("name")) for j in on_path if j.get("type") in MOVING]
    if moving is not None:
        for k, name in enumerate(moving):
            if name not in path_moving:
                listed = ", ".join(path_moving)
                raise HeldJointError(
                    path,
                    ("joints", k),
                    f"{name!r} is not a moving joint between the base and the tip (those are: {listed})",
                )
            if name in moving[:k]:
                raise HeldJointError(path, ("joints", k), f"{name!r} is named twice")
    mimics = {
        str(j.get("name")): j for j in root.findall("joint") if j.get("type") in MOVING and j.find("mimic") is not None
    }
    for k, name in enumerate(moving or []):
        if name in mimics:
            master = mimics[name].find("mimic").get("joint")
            raise HeldJointError(
                path, ("joints", k), f"{name!r} mimics {master!r}: it follows {master!r}, it cannot move on its own"
            )
    moves = set(path_moving if moving is None else moving) - set(mimics)
    for name, value in hold.items():
        joint = by_name.get(name)
        if joint is None or joint.get("type") not in MOVING:
            raise HeldJointError(
                path, ("hold", name), "no revolute, continuous or prismatic joint of that name in the URDF"
            )
        if name in moves:
            raise HeldJointError(
                path,
                ("hold", name),
                "the joint moves (it is on the chain and in mechanism.joints, or there is no mechanism.joints): it cannot be held",
            )
        if joint.get("type") != "continuous":
            low, high = _limits(joint, joint.get("type"), f"{path}:{joint.sourceline}")
            if not low <= value <= high:
                raise HeldJointError(
                    path, ("hold", name), f"{value:g} is outside the joint's limits [{low:g}, {high:g}]"
                )
    held = {name: float(value) for name, value in hold.items()}
    for name in path_moving:
        if name not in moves and name not in mimics:
            held.setdefault(name, 0.0)
    for name in mimics:
        if name in hold:
            master = mimics[name].find("mimic").get("joint")
            raise HeldJointError(
                path, ("hold", name), f"it mimics {master!r}: hold {master!r}, and {name!r} follows it"
            )
    held.update(_mimicked(path, by_name, mimics, moves, held))
    return held


def _mimicked(
    path: Path,
    by_name: dict[str | None, etree._Element],
    mimics: dict[str, etree._Element],
    moves: set[str],
    held: dict[str, float],
) -> dict[str, float]:
    """The value of every moving joint with a <mimic> (on the chain or off it): multiplier times its
    master's held value (0 where nothing holds it) plus offset, as urdfdom and Pinocchio read it. A
    master that moves on the chain would couple two joints' motion (one column of J for two axes):
    refused with what to write instead. A master that is itself a mimic is followed, a loop refused."""
    values: dict[str, float] = {}

    def value_of(name: str, seen: tuple[str, ...]) -> float:
        if name in values:
            return values[name]
        joint = mimics[name]
        mimic = joint.find("mimic")
        where = f"{path}:{mimic.sourceline}"
        master = mimic.get("joint")
        if master is None or master not in by_name or by_name[master].get("type") not in MOVING:
            raise InputError(
                [
                    f"{where}: joint {name!r}: <mimic joint={master!r}>: no revolute, continuous or prismatic joint of that name in the URDF"
                ]
            )
        if master in seen:
            raise InputError(
                [f"{where}: joint {name!r}: its <mimic> joints loop back to it ({' -> '.join((*seen, master))})"]
            )
        if master in moves:
            raise InputError(
                [
                    f"{where}: joint {name!r} mimics {master!r}, which moves on the chain: a joint coupled to a moving one is not supported; hold {master!r} (mechanism.hold, or leave it out of mechanism.joints) and {name!r} follows it"
                ]
            )
        multiplier = float(_numbers(mimic, "multiplier", 1, where, "1")[0])
        offset = float(_numbers(mimic, "offset", 1, where, "0")[0])
        source = value_of(master, (*seen, master)) if master in mimics else held.get(master, 0.0)
        found = multiplier * source + offset
        if joint.get("type") != "continuous":
            low, high = _limits(joint, joint.get("type"), f"{path}:{joint.sourceline}")
            if not low <= found <= high:
                raise InputError(
                    [
                        f"{where}: joint {name!r} mimics {master!r} at {source:g}: {multiplier:g} x {source:g} + {offset:g} = {found:g} is outside its limits [{low:g}, {high:g}]"
                    ]
                )
        values[name] = found
        return found

    for name in mimics:
        value_of(name, (name,))
    return values


def read_urdf(
    path: Path,
    tip: str,
    base: str | None = None,
    raw: bytes | None = None,
    moving: list[str] | None = None,
    hold: dict[str, float] | None = None,
) -> UrdfChain:
    """The serial chain from base to tip (from `raw` when given, else read from `path`); InputError
    lines point into the URDF. With `moving`, only those joints of the path move; the path's others
    and the off-path joints `hold` names are held at their `hold` values (0 by default)."""
    raw = read_source(path) if raw is None else raw
    root = _parse(path, raw)
    by_child, links = _joints(path, root)
    joints = _path_to(path, by_child, links, base, tip)
    held = _held(path, root, joints, moving, hold or {})

    origins, prismatic, names, limits, velocity = [], [], [], [], []
    axes: list[np.ndarray] = []
    bodies = {link.get("name"): link for link in root.findall("link")}
    first = joints[0].find("parent").get("link") if joints else tip
    named = [NamedFrame(first, 0, np.eye(4))]
    radius: list[float] = []
    pending = np.eye(4)  # fixed joints folded so far
    for joint in joints:
        child = bodies.get(joint.find("child").get("link"))
        found = _collision_radius(child, f"{path}:{joint.sourceline}")
        still = joint.get("type") == "fixed" or joint.get("name", "") in held
        if still and radius:  # a link fixed to the body the last joint moves
            radius[-1] = (
                found if math.isnan(radius[-1]) else max(radius[-1], found) if not math.isnan(found) else radius[-1]
            )
        elif not still:
            radius.append(found)
        where, kind, name = f"{path}:{joint.sourceline}", joint.get("type"), joint.get("name", "")
        if kind in ("floating", "planar"):
            raise InputError([f"{where}: joint {name!r}: a {kind} joint is not a serial chain's joint"])
        child_name = joint.find("child").get("link")
        if name in held:  # held still: a fixed joint at its motion by the held value
            pending = pending @ _origin(joint, where) @ _motion(joint, where, held[name])
            named.append(NamedFrame(child_name, len(axes), pending.copy(), name))
            continue
        if kind == "fixed":
            pending = pending @ _origin(joint, where)
            named.append(NamedFrame(child_name, len(axes), pending.copy(), name))
            continue
        origins.append(pending @ _origin(joint, where))
        pending = np.eye(4)
        named.append(NamedFrame(child_name, len(axes) + 1, np.eye(4), name))
        axis = _numbers(joint.find("axis"), "xyz", 3, where, "1 0 0")
        if not np.linalg.norm(axis) > 1e-9:
            raise InputError([f"{where}: joint {name!r}: axis: must not be the zero vector"])
        axes.append(axis)
        prismatic.append(kind == "prismatic")
        names.append(name)
        limits.append(_limits(joint, kind, where))
        velocity.append(_velocity(joint, where))
    if not axes:
        raise ChainEndError(path, "tip", f"no moving joint between the base and {tip!r} in the URDF {str(path)!r}")
    for frame, joint in zip(named[1:], joints, strict=True):
        if frame.name == "world":  # the fixed frame of every log: a world with a parent makes /tf cyclic
            raise InputError(
                [
                    f"{path}:{joint.sourceline}: link 'world' lies on the chain below {first!r}: 'world' is the logs' fixed frame (rename the link, or make it the base)"
                ]
            )
    bounds = np.array(limits)
    slide = [max(abs(lo), abs(hi)) if np.isfinite([lo, hi]).all() else UNLIMITED for lo, hi in bounds[prismatic]]
    try:
        chain = SpatialChain(
            np.array(origins),
            np.array(axes),
            tuple(prismatic),
            pending,
            tuple(names),
            max(slide, default=0.0),
            frames_named=tuple(named),
            frames_off_chain=_off_chain(path, by_child, {frame.name for frame in named}, first, held),
            speed_limits=np.array(velocity, dtype=float),
            inertials=_inertials(bodies, named),
        )
    except ModelError as error:
        raise InputError([f"{path}:1: {error}"]) from None
    return UrdfChain(chain, bounds, np.array(velocity), root.get("name", path.stem), raw, np.array(radius))


def _inertials(bodies: dict[str | None, etree._Element], named: list[NamedFrame]) -> tuple[tuple[str, str], ...]:
    """Each chain link's <inertial> as the URDF writes it (for xjac's capsule drawing of the arm)."""
    out = []
    for frame in named:
        body = bodies.get(frame.name)
        inertial = None if body is None else body.find("inertial")
        if inertial is not None:
            out.append((frame.name, etree.tostring(inertial, encoding="unicode", with_tail=False)))
    return tuple(out)


def _off_chain(
    path: Path, by_child: dict[str, etree._Element], on_chain: set[str], base: str, held: dict[str, float]
) -> tuple[StaticFrame, ...]:
    """Every link under the base that is not on the chain, parents first, at its joint's origin
    (a moving joint off the chain held at its `held` value, else zero): the whole robot gets
    frames, not only its chain."""
    children: dict[str, list[etree._Element]] = {}
    for joint in by_child.values():
        children.setdefault(joint.find("parent").get("link"), []).append(joint)
    out: list[StaticFrame] = []
    waiting = [base, *sorted(on_chain - {base})]
    seen = set(waiting)
    while waiting:
        parent = waiting.pop(0)
        for joint in children.get(parent, []):
            child = joint.find("child").get("link")
            if child in seen:
                continue
            seen.add(child)
            where = f"{path}:{joint.sourceline}"
            value = held.get(joint.get("name", ""), 0.0)
            motion = _motion(joint, where, value) if value and joint.get("type") in MOVING else np.eye(4)
            out.append(StaticFrame(parent, child, _origin(joint, where) @ motion, joint.get("name", "")))
            waiting.append(child)
    return tuple(out)


def _collision_radius(link: etree._Element | None, where: str) -> float:
    """The largest radius of the link's collision cylinders and capsules, NaN when it has none."""
    found = [math.nan]
    for geometry in [] if link is None else link.iterfind("collision/geometry"):
        for shape in ("cylinder", "capsule"):
            element = geometry.find(shape)
            if element is not None:
                value = float(_numbers(element, "radius", 1, where, "0")[0])
                if not (math.isfinite(value) and value >= 0):
                    raise InputError([f"{where}: collision {shape} radius must be finite and >= 0 (got {value:g})"])
                found.append(value)
    return max(found[1:]) if len(found) > 1 else math.nan


def _limits(joint: etree._Element, kind: str | None, where: str) -> tuple[float, float]:
    if kind == "continuous":
        return (-math.inf, math.inf)
    limit = joint.find("limit")
    if limit is None:
        raise InputError([f"{where}: joint {joint.get('name')!r}: a {kind} joint needs <limit lower upper>"])
    low, high = _numbers(limit, "lower", 1, where, "0")[0], _numbers(limit, "upper", 1, where, "0")[0]
    if not low <= high:
        raise InputError([f"{where}: joint {joint.get('name')!r}: limit lower {low:g} > upper {high:g}"])
    if low == high:
        raise InputError(
            [f"{where}: joint {joint.get('name')!r}: limit lower = upper = {low:g} (the joint cannot move)"]
        )
    return (float(low), float(high))


def _velocity(joint: etree._Element, where: str) -> float:
    """The joint's speed limit (inf for 0: none given); a <limit> needs effort and velocity, >= 0,
    as urdfdom requires (it refuses a limit without either)."""
    limit = joint.find("limit")
    if limit is None:
        return math.inf
    for needed in ("effort", "velocity"):
        if limit.get(needed) is None:
            raise InputError([f"{where}: joint {joint.get('name')!r}: <limit> needs {needed}= (urdfdom refuses it)"])
        value = float(_numbers(limit, needed, 1, where, "0")[0])
        if value < 0:
            raise InputError([f"{where}: joint {joint.get('name')!r}: limit {needed} {value:g} is negative"])
    value = float(_numbers(limit, "velocity", 1, where, "0")[0])
    return value if value > 0 else math.inf
