"""A CASPR robot model (its bodies and cables XML files) read into a cdpr scenario, so that a
CASPR user brings a robot in one command (``cdpr import``).

What maps: one rigid link on a 6-DOF joint (``SPATIAL_EULER_XYZ``, ``SPATIAL_QUATERNION``)
with its mass, centre of mass (``com_location``, from the joint's origin, link frame) and
inertia (``<inertia ref="com">``: CASPR assembles [Ixx Ixy Ixz; Ixy Iyy Iyz; Ixz Iyz Izz] as
written, so these are the tensor's entries); ideal cables (``cable_ideal``) each with one
attachment on the base (link 0) and one on the link (link 1), measured from the joint's
origin (``attachment_reference="joint"``) or from the centre of mass (``"com"``: the
centre of mass is added); the tension limits (``force_min``, ``force_max``; cdpr has one pair
for all cables: the narrowest, ``CasprModel.notes`` says so where they differ). CASPR's
gravity is 9.81 m/s² along −z, as cdpr's. CASPR's cables are ideal: the scenario's EA and
rhoA are placeholders for the user to set (the massless plant does not use them). The initial
joint pose ``q_initial`` (x, y, z, then Rx(α) Ry(β) Rz(γ)) becomes the start of a short line.

What does not map is a ``CasprError`` naming the file, the element and why: several links
(a serial chain), another joint (planar, revolute…), other cable models (springs, pulleys
with more attachments), a missing or non-numeric value.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

XML_BYTES = 16 * 2**20
"""The largest CASPR file read [B]."""
SPATIAL_JOINTS = ("SPATIAL_EULER_XYZ", "SPATIAL_QUATERNION")
"""The joints of one free rigid body that cdpr maps."""
PLACEHOLDER_EA = 1.0e6
"""The scenario's cables.EA for CASPR's ideal cables, to be set by the user [N]."""
PLACEHOLDER_RHOA = 0.01
"""The scenario's cables.rhoA for CASPR's ideal cables, to be set by the user [kg/m]."""
LINE_SHARE = 0.1
"""The imported scenario's line: this share of the frame's horizontal span along x,
centred on q_initial [-]."""


class CasprError(ValueError):
    """A CASPR model cdpr cannot map: one line naming the file, the element and why."""


@dataclass
class CasprModel:
    """What the files give: anchors and attachments (n, 3) [m], mass [kg], com (3,) [m],
    inertia (3, 3) [kg·m²], tension limits [N], the initial pose (position [m], quaternion
    (x, y, z, w)), whether it hangs below its anchors, the model's name and notes on what was
    decided."""

    name: str
    anchors: np.ndarray
    attachments: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    f_min: float
    f_max: float
    position: np.ndarray
    quaternion: np.ndarray
    suspended: bool = False
    notes: list[str] = field(default_factory=list)

    def scenario_data(self) -> dict:
        """The scenario (a nested dict, as TOML gives) of the robot on a short line through
        its initial pose (``LINE_SHARE``), the PID on massless cables."""
        from scipy.spatial.transform import Rotation

        span = float(np.ptp(self.anchors[:, 0]))
        half = 0.5 * LINE_SHARE * span
        start, end = self.position - [half, 0, 0], self.position + [half, 0, 0]
        rpy = Rotation.from_quat(self.quaternion).as_euler("xyz", degrees=True)
        return {
            "name": self.name,
            "description": f"imported from CASPR's model {self.name} (cables ideal: set "
            "cables.EA and cables.rhoA for massive cables)",
            "robot": {
                "anchors": self.anchors.tolist(),
                "attachments": self.attachments.tolist(),
                "mass": self.mass,
                "inertia": self.inertia.tolist(),
                "com": self.com.tolist(),
                "suspended": self.suspended,
            },
            "cables": {
                "EA": PLACEHOLDER_EA,
                "rhoA": PLACEHOLDER_RHOA,
                "f_min": self.f_min,
                "f_max": self.f_max,
            },
            "trajectory": {
                "path": "line",
                "start": _rounded(start),
                "end": _rounded(end),
                "orientation": _rounded(rpy),
                "v_max": 0.5,
                "a_max": 1.0,
                "j_max": 5.0,
                "hold": 1.0,
            },
        }


def _rounded(values) -> list[float]:
    return [round(float(v), 9) + 0.0 for v in values]


def model_files(paths: list[Path]) -> tuple[Path, Path]:
    """(bodies, cables): a CASPR model folder's ``*_bodies.xml`` and ``*_cables.xml``, or
    the two files given."""
    missing = [p for p in paths if not p.exists()]
    if missing:
        raise CasprError(f"{missing[0]}: no such folder or file")
    if len(paths) == 1 and paths[0].is_dir():
        folder = paths[0]
        found = [sorted(folder.glob(f"*_{kind}.xml")) for kind in ("bodies", "cables")]
        for kind, files in zip(("bodies", "cables"), found, strict=True):
            if len(files) != 1:
                raise CasprError(
                    f"{folder}: {len(files)} *_{kind}.xml files; a CASPR model folder has one "
                    "(or give the bodies and cables files)"
                )
        return found[0][0], found[1][0]
    if len(paths) != 2:
        raise CasprError(
            "give a CASPR model folder, or its bodies and its cables XML files (in that order)"
        )
    return paths[0], paths[1]


def read_model(bodies: Path, cables: Path, cable_set: str | None = None) -> CasprModel:
    """The model of CASPR's ``bodies`` and ``cables`` files (the cable set ``cable_set``,
    default the file's ``default_cable_set``); suspended when every anchor is above the
    end-effector at its initial pose (CASPR does not say)."""
    from scipy.spatial.transform import Rotation

    body = _link(bodies)
    name = body.get("name") or Path(bodies).stem.removesuffix("_bodies")
    name = re.sub(r"[^A-Za-z0-9._+-]+", "-", name).strip("-.")[:80] or "caspr"
    joint = _child(body, "joint", bodies)
    kind = joint.get("type", "")
    if kind not in SPATIAL_JOINTS:
        raise CasprError(
            f"{bodies}: joint type {kind!r}: cdpr maps one free rigid body "
            f"({', '.join(SPATIAL_JOINTS)}); planar and serial robots are not mapped"
        )
    physical = _child(body, "physical", bodies)
    mass = _number(_child(physical, "mass", bodies), bodies)
    com = _vector(_child(physical, "com_location", bodies), bodies, 3)
    inertia = _inertia(_child(physical, "inertia", bodies), bodies)
    position, quaternion = _initial(joint, kind, bodies)
    anchors, attachments, lows, highs = _cables(cables, cable_set, com)
    notes = []
    held = position + Rotation.from_quat(quaternion).apply(attachments)
    suspended = bool(anchors[:, 2].min() > held[:, 2].max())
    if suspended:
        notes.append(
            "every anchor is above the end-effector at q_initial: imported as a suspended "
            "robot (robot.suspended = true)"
        )
    if len(set(lows)) > 1 or len(set(highs)) > 1:
        notes.append(
            f"the cables' tension limits differ ({min(lows):g}–{max(lows):g} N least, "
            f"{min(highs):g}–{max(highs):g} N most); cdpr's are one pair for all: the "
            f"narrowest, [{max(lows):g}, {min(highs):g}] N"
        )
    return CasprModel(
        name, anchors, attachments, mass, com, inertia, max(lows), min(highs), position,
        quaternion, suspended, notes,
    )  # fmt: skip


def _parsed(path: Path):
    from .owned import FileRefusedError, read_whole

    try:
        return ElementTree.fromstring(read_whole(path, XML_BYTES, "a CASPR model file"))
    except ElementTree.ParseError as exc:
        raise CasprError(f"{path}: not well-formed XML ({exc})") from None
    except FileRefusedError as exc:
        raise CasprError(str(exc)) from None
    except OSError as exc:
        raise CasprError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def _link(path: Path):
    root = _parsed(path)
    links = root.findall("./links/*")
    if root.tag != "bodies_system" or not links:
        raise CasprError(f"{path}: not a CASPR bodies file (<bodies_system><links>…)")
    if len(links) != 1 or links[0].tag != "link_rigid":
        kinds = ", ".join(link.tag for link in links)
        raise CasprError(f"{path}: {len(links)} links ({kinds}); cdpr maps one rigid end-effector")
    return links[0]


def _child(element, tag: str, path: Path):
    found = element.find(tag)
    if found is None:
        raise CasprError(f"{path}: <{element.tag}> has no <{tag}>")
    return found


def _number(element, path: Path) -> float:
    try:
        value = float((element.text or "").strip())
    except ValueError:
        raise CasprError(f"{path}: <{element.tag}> = {element.text!r}: not a number") from None
    if not np.isfinite(value):
        raise CasprError(f"{path}: <{element.tag}> = {element.text!r}: not finite")
    return value


def _vector(element, path: Path, size: int) -> np.ndarray:
    text = element.text
    try:
        values = np.array([float(v) for v in (text or "").split()])
    except ValueError:
        values = np.zeros(0)
    if values.shape != (size,) or not np.all(np.isfinite(values)):
        raise CasprError(
            f"{path}: <{element.tag}> = {text!r}: {size} numbers separated by spaces expected"
        )
    return values


def _inertia(element, path: Path) -> np.ndarray:
    reference = element.get("ref", "com")
    if reference != "com":
        raise CasprError(
            f"{path}: <inertia ref={reference!r}>: cdpr maps the inertia about the centre of "
            'mass (ref="com")'
        )
    get = {tag: _number(_child(element, tag, path), path) for tag in
           ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")}  # fmt: skip
    return np.array(
        [
            [get["Ixx"], get["Ixy"], get["Ixz"]],
            [get["Ixy"], get["Iyy"], get["Iyz"]],
            [get["Ixz"], get["Iyz"], get["Izz"]],
        ]
    )


def _initial(joint, kind: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The joint's q_initial: position and quaternion (x, y, z, w)."""
    from scipy.spatial.transform import Rotation

    text = joint.get("q_initial")
    size = 6 if kind == "SPATIAL_EULER_XYZ" else 7
    if text is None:
        q = np.zeros(size)
        if size == 7:
            q[3] = 1.0
    else:
        q = _vector(_Text(text, "joint q_initial"), path, size)
    if kind == "SPATIAL_EULER_XYZ":  # R = Rx(α) Ry(β) Rz(γ): intrinsic x, y, z
        return q[:3], Rotation.from_euler("XYZ", q[3:]).as_quat()
    if not np.linalg.norm(q[3:]) > 0:
        raise CasprError(f"{path}: joint q_initial = {text!r}: a quaternion of zero length")
    return q[:3], Rotation.from_quat(q[[4, 5, 6, 3]]).as_quat()  # CASPR's (w, x, y, z)


class _Text:
    """A value read from an attribute, shown in errors as its element would be."""

    def __init__(self, text: str, tag: str) -> None:
        self.text, self.tag = text, tag


def _cables(path: Path, cable_set: str | None, com: np.ndarray):
    root = _parsed(path)
    if root.tag != "cables":
        raise CasprError(f"{path}: not a CASPR cables file (<cables>…)")
    wanted = cable_set or root.get("default_cable_set")
    sets = {s.get("id"): s for s in root.findall("cable_set")}
    if wanted not in sets:
        raise CasprError(
            f"{path}: no cable set {wanted!r}; the file has {', '.join(map(repr, sets)) or 'none'}"
        )
    anchors, attachments, lows, highs = [], [], [], []
    for cable in sets[wanted]:
        label = f"{path}: cable {cable.get('name', len(anchors) + 1)!r}"
        if cable.tag != "cable_ideal":
            raise CasprError(f"{label}: <{cable.tag}>: cdpr maps ideal cables (cable_ideal)")
        reference = cable.get("attachment_reference", "joint")
        if reference not in ("joint", "com"):
            raise CasprError(f"{label}: attachment_reference {reference!r}: joint or com expected")
        properties = _child(cable, "properties", path)
        lows.append(_number(_child(properties, "force_min", path), path))
        highs.append(_number(_child(properties, "force_max", path), path))
        points = _child(cable, "attachments", path).findall("attachment")
        links = [(_child(p, "link", path).text or "").strip() for p in points]
        if links != ["0", "1"]:
            raise CasprError(
                f"{label}: attachments on links {links}; cdpr maps one on the base (0) then "
                "one on the end-effector (1)"
            )
        anchors.append(_vector(_child(points[0], "location", path), path, 3))
        held = _vector(_child(points[1], "location", path), path, 3)
        attachments.append(held + com if reference == "com" else held)
    if not anchors:
        raise CasprError(f"{path}: cable set {wanted!r} has no cables")
    return np.array(anchors), np.array(attachments), lows, highs


def import_model(paths: list[Path], cable_set: str | None = None):
    """The cdpr scenario of a CASPR model (``model_files``, ``read_model``) and the notes on
    what changed; the scenario is validated (a ScenarioError if cdpr refuses the robot)."""
    from .scenario import from_dict

    model = read_model(*model_files([Path(p) for p in paths]), cable_set)
    return from_dict(model.scenario_data()), model.notes
