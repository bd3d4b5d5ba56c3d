"""Write urdf/atlas_v3.urdf from the Atlas v3 facts.

The facts (link masses, inertias and inertial origins; joint origins, axes,
limits and damping) are read from the DRC-era reference description
(osrf/drcsim, Apache-2.0) that ships beside the project in
``../shared/reference/atlas_v3/``. Everything else is ours: the geometry is a
set of primitives (cylinders along each limb, boxes for pelvis, torso, head,
hands and feet) so that the model loads without meshes and reads as a humanoid
in Rerun. The foot collision is the reference box (0.26 x 0.124887 x 0.05 m,
sole 0.0811 m below the ankle).

Run from the repository root:  python scripts/generate_urdf.py [REFERENCE_DIR]
"""

from __future__ import annotations

import math
import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_REFERENCE = ROOT.parent / "shared" / "reference" / "atlas_v3"

ACTUATED = [
    "back_bkz",
    "back_bky",
    "back_bkx",
    "neck_ry",
    *[f"{s}_arm_{j}" for s in "lr" for j in ("shy", "shx", "ely", "elx", "wry", "wrx")],
    *[f"{s}_leg_{j}" for s in "lr" for j in ("hpz", "hpx", "hpy", "kny", "aky", "akx")],
]
# Leg effort limits [N m] (the reference README's table). The model uses the v4 values: with
# the v3 ones (knee 220 N m) the knees sit at their limit for much of every stance and the robot
# reaches 0.40 m/s when asked for 0.5; see docs/model.md for the measurement.
LEG_EFFORT_V3 = {"hpz": 110.0, "hpx": 180.0, "hpy": 260.0, "kny": 220.0, "aky": 700.0, "akx": 90.0}
LEG_EFFORT_V4 = {"hpz": 275.0, "hpx": 530.0, "hpy": 840.0, "kny": 890.0, "aky": 740.0, "akx": 360.0}
LEG_EFFORT = LEG_EFFORT_V3 if os.environ.get("WALKCTL_LEG_LIMITS") == "v3" else LEG_EFFORT_V4
FOOT_BOX_SIZE = (0.26, 0.124887, 0.05)
FOOT_BOX_CENTER = (0.048, 0.0, -0.056119)

GREY = (0.55, 0.57, 0.60, 1.0)
DARK = (0.25, 0.27, 0.30, 1.0)
ORANGE = (0.90, 0.50, 0.15, 1.0)
BLUE = (0.25, 0.45, 0.80, 1.0)
RED = (0.80, 0.30, 0.25, 1.0)


def _rpy_z_to(direction: np.ndarray) -> tuple[float, float, float]:
    """URDF rpy of a rotation that maps +z onto ``direction``."""
    z = np.array([0.0, 0.0, 1.0])
    d = direction / np.linalg.norm(direction)
    axis = np.cross(z, d)
    s, c = np.linalg.norm(axis), float(np.dot(z, d))
    if s < 1e-12:
        rot = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = axis / s
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        angle = math.atan2(s, c)
        rot = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx
    pitch = math.asin(-max(-1.0, min(1.0, rot[2, 0])))
    roll = math.atan2(rot[2, 1], rot[2, 2])
    yaw = math.atan2(rot[1, 0], rot[0, 0])
    return roll, pitch, yaw


def _fmt(values) -> str:
    return " ".join(f"{v:.6g}" if abs(v) > 1e-12 else "0" for v in values)


def _segment(p1, radius: float, rgba, p0=(0.0, 0.0, 0.0), shrink: float = 0.0):
    """A cylinder from p0 to p1 (link frame), optionally shortened at both ends."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    length = float(np.linalg.norm(d)) - 2 * shrink
    return ("cylinder", (radius, max(length, 0.02)), tuple((p0 + p1) / 2), _rpy_z_to(d), rgba)


def _box(size, center, rgba, rpy=(0.0, 0.0, 0.0)):
    return ("box", tuple(size), tuple(center), tuple(rpy), rgba)


def _sphere(radius, center, rgba):
    return ("sphere", (radius,), tuple(center), (0.0, 0.0, 0.0), rgba)


def _shapes(link: str, child_origins: dict[str, tuple[float, float, float]]) -> list:
    """Our primitive geometry for one link: (kind, size, xyz, rpy, rgba)."""
    side = 1.0 if link.startswith("l_") else -1.0
    base = link[2:] if link[:2] in ("l_", "r_") else link
    child = next(iter(child_origins.values()), None)
    if link == "pelvis":
        return [_box((0.20, 0.30, 0.14), (0.0, 0.0, 0.03), DARK)]
    if link == "ltorso":
        return [_segment((0, 0, 0.162), 0.065, GREY)]
    if link == "mtorso":
        return [_sphere(0.07, (0.0, 0.0, 0.025), GREY)]
    if link == "utorso":
        return [
            _box((0.30, 0.34, 0.42), (0.0, 0.0, 0.26), ORANGE),  # chest
            _box((0.20, 0.38, 0.40), (-0.22, 0.0, 0.30), GREY),  # backpack
        ]
    if link == "head":
        return [_box((0.14, 0.15, 0.15), (-0.06, 0.0, 0.04), DARK)]
    if base == "hand":
        return [_box((0.09, 0.13, 0.06), (0.0, side * 0.07, 0.0), DARK)]
    if base == "foot":
        return [_box(FOOT_BOX_SIZE, FOOT_BOX_CENTER, DARK)]
    if base == "talus":
        return [_sphere(0.035, (0.0, 0.0, 0.0), GREY)]
    if base == "uglut":
        return [_sphere(0.05, (0.0, 0.0, 0.0), GREY)]
    radius = {
        "clav": 0.045,
        "scap": 0.05,
        "uarm": 0.05,
        "larm": 0.045,
        "farm": 0.04,
        "lglut": 0.05,
        "uleg": 0.075,
        "lleg": 0.06,
    }.get(base)
    if radius is not None and child is not None:
        rgba = BLUE if link.startswith("l_") else RED
        if base == "lleg":  # stop the shank above the ankle so only the sole meets the ground
            return [_segment(np.asarray(child) * 0.9, radius, rgba)]
        return [_segment(child, radius, rgba)]
    return []  # sensor frames: inertia only


NO_COLLISION = {"l_talus", "r_talus", "l_uglut", "r_uglut", "mtorso"}


def _float_list(text: str | None, n: int = 3) -> list[float]:
    return [float(x) for x in (text or " ".join(["0"] * n)).split()]


def generate(reference: Path) -> str:
    body = ET.parse(reference / "atlas_v3_simple_shapes.urdf").getroot()
    head_src = ET.parse(reference / "multisense_sl_v3.urdf").getroot()
    links = {lk.get("name"): lk for lk in body.findall("link")}
    links["head"] = head_src.find("link[@name='head']")  # the multisense head, not the commented v3 one
    joints = body.findall("joint")

    children: dict[str, dict[str, tuple]] = {}
    for j in joints:
        origin = j.find("origin")
        children.setdefault(j.find("parent").get("link"), {})[j.get("name")] = tuple(_float_list(origin.get("xyz")))

    keep = {"pelvis"} | {j.find("child").get("link") for j in joints}
    keep = {n for n in keep if links.get(n) is not None and links[n].find("inertial") is not None}

    out = ET.Element("robot", name="atlas_v3")
    out.append(
        ET.Comment(
            " Generated by scripts/generate_urdf.py: inertial and joint facts from the Atlas v3 "
            "reference (osrf/drcsim, Apache-2.0); primitive geometry by walkctl. Do not edit. "
        )
    )
    order = ["pelvis"] + [j.find("child").get("link") for j in joints]
    for name in [n for n in dict.fromkeys(order) if n in keep]:
        src = links[name]
        link = ET.SubElement(out, "link", name=name)
        inertial_src = src.find("inertial")
        inertial = ET.SubElement(link, "inertial")
        o = inertial_src.find("origin")
        ET.SubElement(
            inertial,
            "origin",
            xyz=_fmt(_float_list(o.get("xyz") if o is not None else None)),
            rpy=_fmt(_float_list(o.get("rpy") if o is not None else None)),
        )
        ET.SubElement(inertial, "mass", value=inertial_src.find("mass").get("value"))
        inertia_src = inertial_src.find("inertia")
        ET.SubElement(
            inertial, "inertia", **{k: inertia_src.get(k) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        )
        for kind, size, xyz, rpy, rgba in _shapes(name, children.get(name, {})):
            tags = ("visual",) if name in NO_COLLISION else ("visual", "collision")
            for tag in tags:
                el = ET.SubElement(link, tag)
                ET.SubElement(el, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
                geom = ET.SubElement(el, "geometry")
                if kind == "box":
                    ET.SubElement(geom, "box", size=_fmt(size))
                elif kind == "cylinder":
                    ET.SubElement(geom, "cylinder", radius=f"{size[0]:.6g}", length=f"{size[1]:.6g}")
                else:
                    ET.SubElement(geom, "sphere", radius=f"{size[0]:.6g}")
                if tag == "visual":
                    mat = ET.SubElement(el, "material", name=f"{name}_{kind}")
                    ET.SubElement(mat, "color", rgba=_fmt(rgba))

    for j in joints:
        name, child = j.get("name"), j.find("child").get("link")
        if child not in keep:
            continue
        joint = ET.SubElement(out, "joint", name=name, type=j.get("type"))
        o = j.find("origin")
        ET.SubElement(joint, "origin", xyz=_fmt(_float_list(o.get("xyz"))), rpy=_fmt(_float_list(o.get("rpy"))))
        ET.SubElement(joint, "parent", link=j.find("parent").get("link"))
        ET.SubElement(joint, "child", link=child)
        if j.get("type") == "revolute":
            ET.SubElement(joint, "axis", xyz=_fmt(_float_list(j.find("axis").get("xyz"))))
            dyn = j.find("dynamics")
            ET.SubElement(joint, "dynamics", damping=dyn.get("damping", "0"), friction="0")
            lim = j.find("limit")
            effort = float(lim.get("effort"))
            if "_leg_" in name:
                effort = LEG_EFFORT[name.split("_")[-1]]
            ET.SubElement(
                joint,
                "limit",
                effort=f"{effort:g}",
                velocity=lim.get("velocity"),
                lower=lim.get("lower"),
                upper=lim.get("upper"),
            )

    revolute = [j.get("name") for j in out.findall("joint") if j.get("type") == "revolute"]
    if sorted(revolute) != sorted(ACTUATED):
        raise SystemExit(f"unexpected joint set: {sorted(set(revolute) ^ set(ACTUATED))}")
    ET.indent(out)
    return '<?xml version="1.0"?>\n' + ET.tostring(out, encoding="unicode") + "\n"


def main() -> None:
    reference = Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_REFERENCE
    target = ROOT / "urdf" / "atlas_v3.urdf"
    target.write_text(generate(reference))
    print(f"wrote {target.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
