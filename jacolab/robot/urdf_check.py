"""Check a URDF before PyBullet or Pinocchio sees it: every model they could crash on is refused.

PyBullet 3.2.7 and Pinocchio trust their input. Measured on this project's machine, before this
check existed: duplicate joint names killed the process (SIGSEGV); a zero joint axis made
``calculateJacobian`` raise ``SystemError``; a NaN origin reached numpy as ``SVD did not
converge``; ``lower > upper`` was silently treated as "no limit"; a chain of 128 or more joints
made ``getLinkState`` fail; a one-joint arm broke Pinocchio's Jacobian indexing (``IndexError``).
:func:`check_urdf` finds each of these first and raises a
:class:`~jacolab.errors.RobotModelError` naming the element (and its line in the file).

Parsing uses the standard library's expat parser (:mod:`xml.parsers.expat`) with **no document
type declaration allowed**: a URDF never needs one, and refusing it refuses every entity, so an
XML bomb ("billion laughs") or an external entity (``SYSTEM "file:///etc/passwd"``) is never
expanded or fetched. Only regular files up to :data:`MAX_URDF_BYTES` are read.

Checked (``<joint>`` types revolute, continuous, prismatic are *movable*):

* a ``<robot>`` root; unique ``<link>`` names and unique ``<joint>`` names;
* every ``<origin xyz rpy>`` (joints, visuals, collisions, inertials) and ``<axis xyz>`` three
  finite numbers; a movable joint's axis not zero (``|axis| > 1e-12``);
* ``<limit lower upper>`` finite with ``lower <= upper`` on revolute and prismatic joints, and
  ``velocity``/``effort`` finite and >= 0;
* every link's ``<inertial>``: ``<mass value>`` finite and >= 0 (a negative mass made
  PyBullet's ``calculateJacobian`` raise ``SystemError``), ``<inertia ixx .. izz>`` finite with
  the moments ``ixx``, ``iyy``, ``izz`` >= 0 (indefinite products of inertia are accepted: real
  models ship them, and Jacobians never use inertia);
* each joint's parent and child links exist, no link is the child of two joints, no cycle;
* at most :data:`MAX_JOINTS` joints;
* with ``tool_link``: the link exists and at least :data:`MIN_ARM_JOINTS` movable joints lie on
  the chain from the root to it (the elbow sweep moves one joint and holds the others).
"""

from __future__ import annotations

import math
import os
import stat
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

from jacolab.errors import RobotModelError

MAX_URDF_BYTES = 64 * 1024 * 1024
"""Largest URDF file read (64 MiB; the UR5's is 13 KB)."""

MAX_JOINTS = 127
"""Most joints a URDF may have. PyBullet 3.2.7 makes one link per joint and its ``getLinkState``
fails from a 128-joint serial chain on (measured: 127 works, 128 fails)."""

MIN_ARM_JOINTS = 2
"""Fewest movable joints on the chain to the tool link: the elbow and at least one other (a
one-joint arm has a rank-1 Jacobian everywhere: nothing to monitor)."""

MOVABLE = ("revolute", "continuous", "prismatic")
_ZERO_AXIS = 1e-12


@dataclass
class _Element:
    tag: str
    attrib: dict[str, str]
    line: int
    children: list[_Element] = field(default_factory=list)

    def find_all(self, tag: str) -> list[_Element]:
        return [c for c in self.children if c.tag == tag]

    def find(self, tag: str) -> _Element | None:
        hits = self.find_all(tag)
        return hits[0] if hits else None


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` as written: name, type, parent and child link, line in the file, and
    the joint it follows when it has a ``<mimic joint="...">`` (None otherwise)."""

    name: str
    type: str
    parent: str
    child: str
    line: int
    mimic: str | None = None


@dataclass(frozen=True)
class UrdfSummary:
    """What :func:`check_urdf` found: link names, joints, and the root link."""

    links: tuple[str, ...]
    joints: tuple[UrdfJoint, ...]
    root: str


def _read(path: Path) -> bytes:
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise RobotModelError(f"Cannot read the URDF {path}: {exc.strerror}.") from None
    with os.fdopen(fd, "rb") as fh:
        info = os.fstat(fh.fileno())
        if not stat.S_ISREG(info.st_mode):
            raise RobotModelError(f"The URDF {path} is not a regular file (a FIFO or device?); "
                                  "give a .urdf file.")
        if info.st_size > MAX_URDF_BYTES:
            raise RobotModelError(f"The URDF {path} is {info.st_size / 2**20:.0f} MiB; at most "
                                  f"{MAX_URDF_BYTES // 2**20} MiB is read.")
        return fh.read(MAX_URDF_BYTES + 1)


def _parse(data: bytes, path: Path) -> _Element:
    parser = xml.parsers.expat.ParserCreate()
    stack: list[_Element] = []
    roots: list[_Element] = []

    def refuse_doctype(*_args: object) -> None:
        raise RobotModelError(
            f"The URDF {path} has a document type declaration (<!DOCTYPE ...>, line "
            f"{parser.CurrentLineNumber}); URDF needs none and entities are refused (no XML "
            "entity expansion, no external files)."
        )

    def start(tag: str, attrib: dict[str, str]) -> None:
        element = _Element(tag, attrib, parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)

    def end(_tag: str) -> None:
        stack.pop()

    parser.StartDoctypeDeclHandler = refuse_doctype
    parser.EntityDeclHandler = refuse_doctype
    parser.ExternalEntityRefHandler = refuse_doctype  # type: ignore[assignment]
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        raise RobotModelError(
            f"jacolab could not parse the URDF {path}: not well-formed XML "
            f"({xml.parsers.expat.errors.messages[exc.code]}) at line {exc.lineno}, column "
            f"{exc.offset}."
        ) from None
    if not roots or roots[0].tag != "robot":
        got = roots[0].tag if roots else "nothing"
        raise RobotModelError(f"The URDF {path} has <{got}> as its root element, not <robot>.")
    return roots[0]


def _triple(text: str | None, default: tuple[float, float, float], what: str, path: Path,
            line: int) -> tuple[float, float, float]:
    if text is None:
        return default
    parts = text.split()
    try:
        values = tuple(float(x) for x in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise RobotModelError(
            f"The URDF {path}: {what} = {text!r} (line {line}) is not three finite numbers."
        )
    return values[0], values[1], values[2]


def _number(element: _Element, key: str, what: str, path: Path) -> float | None:
    text = element.attrib.get(key)
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise RobotModelError(
            f"The URDF {path}: {what} {key} = {text!r} (line {element.line}) is not a finite "
            "number."
        )
    return value


def _check_origins(element: _Element, owner: str, path: Path) -> None:
    """Every <origin> at any depth under ``element`` (visual, collision, inertial, joint)."""
    for child in element.children:
        where = f"{owner} <{child.tag}>" if child.tag != "origin" else owner
        if child.tag == "origin":
            for key in ("xyz", "rpy"):
                _triple(child.attrib.get(key), (0.0, 0.0, 0.0), f"{owner} origin {key}", path,
                        child.line)
        else:
            _check_origins(child, where, path)


_PRINCIPAL = ("ixx", "iyy", "izz")
"""The diagonal moments, refused when negative. Off-diagonal products that make the matrix
indefinite are accepted: real models ship them (example-robot-data's romeo and tiago) and the
Jacobians never use inertia."""


def _check_inertial(link: _Element, name: str, path: Path) -> None:
    """A link's ``<inertial>``: mass finite and >= 0, inertia finite with ixx, iyy, izz >= 0."""
    inertial = link.find("inertial")
    if inertial is None:
        return
    owner = f"link {name!r} <inertial>"
    mass_el = inertial.find("mass")
    if mass_el is not None:
        mass = _number(mass_el, "value", f"{owner} mass", path)
        if mass is not None and mass < 0:
            raise RobotModelError(
                f"The URDF {path}: {owner} mass value = {mass:g} kg (line {mass_el.line}) is "
                "negative; a link's mass must be >= 0 kg (0 for a massless frame)."
            )
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        return
    values = {key: _number(inertia_el, key, f"{owner} inertia", path) or 0.0
              for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    # rounding in the file: icub's ixx = iyy = -5.4e-20 kg m^2 (a link with no inertia) is a zero
    rounding = max(1e-9 * max(abs(values[k]) for k in _PRINCIPAL), 1e-12)
    for key in _PRINCIPAL:
        value = values[key]
        if value < -rounding:
            raise RobotModelError(
                f"The URDF {path}: {owner} inertia {key} = {value:g} kg m^2 (line "
                f"{inertia_el.line}) is negative; the moments ixx, iyy and izz of a rotational "
                "inertia are >= 0 (the matrix is positive semi-definite)."
            )


def _unique(elements: list[_Element], kind: str, path: Path) -> list[str]:
    names: list[str] = []
    lines: dict[str, list[int]] = {}
    for e in elements:
        name = e.attrib.get("name")
        if not name:
            raise RobotModelError(f"The URDF {path}: a <{kind}> at line {e.line} has no name.")
        names.append(name)
        lines.setdefault(name, []).append(e.line)
    dup = {n: ls for n, ls in lines.items() if len(ls) > 1}
    if dup:
        shown = "; ".join(f"{n!r} at lines {', '.join(map(str, ls))}" for n, ls in dup.items())
        raise RobotModelError(
            f"The URDF {path} defines the same {kind} name more than once: {shown}. "
            f"{kind.capitalize()} names must be unique (PyBullet crashes on a duplicate)."
        )
    return names


def _check_joint(e: _Element, name: str, jtype: str, path: Path) -> None:
    owner = f"joint {name!r}"
    _check_origins(e, owner, path)
    axis_el = e.find("axis")
    if jtype in MOVABLE:
        axis = _triple(None if axis_el is None else axis_el.attrib.get("xyz"), (1.0, 0.0, 0.0),
                       f"{owner} axis xyz", path, e.line if axis_el is None else axis_el.line)
        if math.sqrt(sum(a * a for a in axis)) <= _ZERO_AXIS:
            raise RobotModelError(
                f"The URDF {path}: {owner} (line {e.line}) has a zero axis xyz = "
                f"{axis_el.attrib.get('xyz') if axis_el is not None else ''!r}; a {jtype} joint "
                "needs a non-zero axis (it is normalised)."
            )
    limit = e.find("limit")
    if limit is not None:
        lower = _number(limit, "lower", f"{owner} limit", path)
        upper = _number(limit, "upper", f"{owner} limit", path)
        for key in ("velocity", "effort"):
            value = _number(limit, key, f"{owner} limit", path)
            if value is not None and value < 0:
                raise RobotModelError(f"The URDF {path}: {owner} limit {key} = {value:g} (line "
                                      f"{limit.line}) is negative.")
        if jtype in ("revolute", "prismatic") and lower is not None and upper is not None \
                and lower > upper:
            unit = "m" if jtype == "prismatic" else "rad"
            raise RobotModelError(
                f"The URDF {path}: {owner} (line {limit.line}) has lower = {lower:g} {unit} > "
                f"upper = {upper:g} {unit}; swap them (PyBullet would silently treat the joint "
                "as unlimited)."
            )


def check_urdf(path: str | Path, tool_link: str | None = None) -> UrdfSummary:
    """Check the URDF at ``path`` (module docstring); return its links, joints and root link.

    Raises :class:`~jacolab.errors.RobotModelError` naming the first bad element. A tool link
    that is not in the file is left to the caller (it lists the valid names).
    """
    path = Path(path)
    root = _parse(_read(path), path)
    link_elements = root.find_all("link")
    joint_elements = root.find_all("joint")
    if not link_elements:
        raise RobotModelError(f"The URDF {path} has no <link> element: there is no robot in it.")
    links = _unique(link_elements, "link", path)
    names = _unique(joint_elements, "joint", path)
    if len(joint_elements) > MAX_JOINTS:
        raise RobotModelError(
            f"The URDF {path} has {len(joint_elements)} joints; at most {MAX_JOINTS} are "
            "accepted (PyBullet's getLinkState fails from 128 on)."
        )
    for e, name in zip(link_elements, links, strict=True):
        _check_origins(e, f"link {name!r}", path)
        _check_inertial(e, name, path)
    joints: list[UrdfJoint] = []
    link_set = set(links)
    parent_of: dict[str, str] = {}
    for e, name in zip(joint_elements, names, strict=True):
        jtype = e.attrib.get("type", "")
        parent_el, child_el = e.find("parent"), e.find("child")
        parent = "" if parent_el is None else parent_el.attrib.get("link", "")
        child = "" if child_el is None else child_el.attrib.get("link", "")
        for role, link in (("parent", parent), ("child", child)):
            if link not in link_set:
                raise RobotModelError(
                    f"The URDF {path}: joint {name!r} (line {e.line}) names the {role} link "
                    f"{link!r}, which is not a <link> of the file."
                )
        if child in parent_of:
            raise RobotModelError(
                f"The URDF {path}: link {child!r} is the child of two joints ({parent_of[child]!r} "
                f"and {name!r}); a URDF is a tree."
            )
        parent_of[child] = name
        _check_joint(e, name, jtype, path)
        mimic_el = e.find("mimic")
        mimic = None if mimic_el is None else mimic_el.attrib.get("joint", "")
        joints.append(UrdfJoint(name, jtype, parent, child, e.line, mimic))
    by_name = {j.name: j for j in joints}
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        shown = ", ".join(roots[:5]) or "none: a cycle"
        raise RobotModelError(
            f"The URDF {path} has {len(roots)} root links ({shown}); a URDF tree has exactly one "
            "link that is no joint's child."
        )
    if tool_link is not None and tool_link in link_set:
        movable = _movable_chain(tool_link, parent_of, by_name, path)
        if len(movable) < MIN_ARM_JOINTS:
            if tool_link == roots[0]:
                what = (f"{tool_link!r} is the URDF's root link (the base: no joint moves it), so "
                        "it cannot be the tool link")
            elif not movable:
                what = (f"{tool_link!r} is fixed to the URDF's root link {roots[0]!r} (no movable "
                        "joint between them: it is part of the base), so it cannot be the tool "
                        "link")
            else:
                what = (f"the chain to the tool link {tool_link!r} has {len(movable)} movable "
                        f"joint(s) ({', '.join(reversed(movable)) or 'none'})")
            depth = {name: len(_movable_chain(name, parent_of, by_name, path)) for name in links}
            fit = sorted((n for n in links if depth[n] >= MIN_ARM_JOINTS), key=lambda n: -depth[n])
            more = f" and {len(fit) - 10} more" if len(fit) > 10 else ""
            choices = (f"Choices: {', '.join(fit[:10])}{more}." if fit
                       else "No link of this URDF has that many.")
            raise RobotModelError(
                f"The URDF {path}: {what}; the tool link must be a link after the arm joints, "
                f"at least {MIN_ARM_JOINTS} movable ones (the elbow and another). {choices}"
            )
    return UrdfSummary(tuple(links), tuple(joints), roots[0])


def _movable_chain(
    link: str, parent_of: dict[str, str], by_name: dict[str, UrdfJoint], path: Path
) -> list[str]:
    """The movable joints from ``link`` up to the root, nearest first."""
    movable: list[str] = []
    seen: set[str] = set()
    while link in parent_of:
        if link in seen:
            raise RobotModelError(f"The URDF {path} has a cycle of joints through {link!r}.")
        seen.add(link)
        joint = by_name[parent_of[link]]
        if joint.type in MOVABLE:
            movable.append(joint.name)
        link = joint.parent
    return movable
