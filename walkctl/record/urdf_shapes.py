"""Primitive visual geometry of a URDF, for the recorder (no simulator, no Rerun)."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from walkctl.record.sample import LinkShape

DEFAULT_RGBA: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)


def load_link_names(urdf_path: Path | str) -> list[str]:
    """Every link of the URDF, in file order."""
    root = ET.parse(urdf_path).getroot()
    return [link.attrib["name"] for link in root.findall("link")]


def load_link_shapes(urdf_path: Path | str) -> list[LinkShape]:
    """One LinkShape per box / cylinder / sphere <visual>; other geometry is skipped with a warning."""
    root = ET.parse(urdf_path).getroot()
    named_rgba = {
        material.attrib["name"]: _parse_rgba(material)
        for material in root.findall("material")
        if material.find("color") is not None
    }
    shapes: list[LinkShape] = []
    for link in root.findall("link"):
        link_name = link.attrib["name"]
        for visual in link.findall("visual"):
            geometry = visual.find("geometry")
            primitive = None if geometry is None or len(geometry) == 0 else geometry[0]
            size = None if primitive is None else _parse_size(primitive)
            if primitive is None or size is None:
                kind = "nothing" if primitive is None else primitive.tag
                warnings.warn(f"link {link_name!r}: {kind} visual skipped", stacklevel=2)
                continue
            origin = visual.find("origin")
            xyz = _floats(origin, "xyz", 3)
            rpy = _floats(origin, "rpy", 3)
            shapes.append(
                LinkShape(
                    link=link_name,
                    kind=primitive.tag,
                    size=size,
                    position_in_link=(xyz[0], xyz[1], xyz[2]),
                    quaternion_xyzw_in_link=quaternion_xyzw_from_rpy(rpy[0], rpy[1], rpy[2]),
                    rgba=_material_rgba(visual.find("material"), named_rgba),
                )
            )
    return shapes


def quaternion_xyzw_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """URDF rpy [rad] (fixed axes X, Y, Z: R = Rz(yaw) Ry(pitch) Rx(roll)) as a unit quaternion xyzw."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return (
        float(sr * cp * cy - cr * sp * sy),
        float(cr * sp * cy + sr * cp * sy),
        float(cr * cp * sy - sr * sp * cy),
        float(cr * cp * cy + sr * sp * sy),
    )


def _parse_size(primitive: ET.Element) -> tuple[float, ...] | None:
    if primitive.tag == "box":
        return tuple(_floats(primitive, "size", 3))
    if primitive.tag == "cylinder":
        return (float(primitive.attrib["radius"]), float(primitive.attrib["length"]))
    if primitive.tag == "sphere":
        return (float(primitive.attrib["radius"]),)
    return None


def _material_rgba(
    material: ET.Element | None, named_rgba: dict[str, tuple[float, float, float, float]]
) -> tuple[float, float, float, float]:
    if material is None:
        return DEFAULT_RGBA
    if material.find("color") is not None:
        return _parse_rgba(material)
    return named_rgba.get(material.attrib.get("name", ""), DEFAULT_RGBA)


def _parse_rgba(material: ET.Element) -> tuple[float, float, float, float]:
    r, g, b, a = _floats(material.find("color"), "rgba", 4)
    return (r, g, b, a)


def _floats(element: ET.Element | None, attribute: str, count: int) -> list[float]:
    """A whitespace-separated attribute; zeros when the element or attribute is absent (URDF default)."""
    if element is None or attribute not in element.attrib:
        return [0.0] * count
    values = [float(v) for v in element.attrib[attribute].split()]
    if len(values) != count:
        raise ValueError(f"URDF {element.tag} {attribute}={element.attrib[attribute]!r}: expected {count} numbers")
    return values
