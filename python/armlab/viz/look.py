"""The look of every figure that needs no plotting library: the link palette and material colours,
the names figures show, and the flat-face shading of the 3D pictures. :mod:`armlab.viz.style` (the
matplotlib side) and the compiled raster figures of the command line (:mod:`armlab.viz.raster`)
both read it, so a PNG drawn either way has the same colours.

Colours are ``"#rrggbb"`` strings or RGB triples in [0, 1] (any other matplotlib colour string, such
as ``"C0"`` or ``"red"``, is read by matplotlib on first use); view angles ``(elevation, azimuth)``
are degrees, as mplot3d takes them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from armlab.errors import ArgumentError

__all__ = [
    "PALETTE",
    "BASE_COLOR",
    "MATERIAL_COLORS",
    "AXIS_COLORS",
    "SHADOW_COLOR",
    "DEFAULT_VIEW",
    "to_rgb",
    "link_colors",
    "face_colors",
    "body_names",
    "display_name",
    "view_vector",
    "default_light",
    "shade",
]

#: Link colours, link 1 first (muted, distinguishable, and readable in greyscale by lightness).
PALETTE = (
    "#4a7bb7",  # blue
    "#e8903c",  # orange
    "#53a06d",  # green
    "#c9505f",  # red
    "#8a6cbf",  # purple
    "#3aa6b4",  # teal
    "#b58a3f",  # ochre
    "#d67fb6",  # pink
)
#: Colour of the fixed base (frame 0) geometry.
BASE_COLOR = "#a9afb7"
#: Colours of the base's shapes by their material name (other materials take ``BASE_COLOR``).
MATERIAL_COLORS = {"steel": "#6e757e", "stainless_304": "#8b9299"}
#: Colours of the frames' x, y and z axes: red, green, blue.
AXIS_COLORS = ("#d62728", "#2ca02c", "#1f77b4")
#: Colour of the arm's shadow on the floor.
SHADOW_COLOR = "#d5d8dd"
#: The camera of the 3D pictures: (elevation, azimuth) in degrees.
DEFAULT_VIEW = (22.0, -58.0)


def to_rgb(color: Any) -> np.ndarray:
    """(3,) RGB in [0, 1] of a colour: ``"#rrggbb"`` (or ``"#rgb"``), an RGB or RGBA sequence in
    [0, 1] (alpha dropped), or any other colour string matplotlib reads (``"C0"``, ``"red"``,
    ``"0.5"``; matplotlib is imported for those only)."""
    if isinstance(color, str):
        h = color.strip()
        if h.startswith("#") and len(h) in (4, 7) and all(c in _HEX for c in h[1:].lower()):
            h = h[1:] if len(h) == 7 else "".join(c * 2 for c in h[1:])
            return np.array([int(h[k : k + 2], 16) / 255.0 for k in (0, 2, 4)])
        from matplotlib import colors as mcolors

        try:
            return np.array(mcolors.to_rgb(color))
        except ValueError as err:
            raise ArgumentError(
                f"colour: expected a colour name or '#rrggbb', got {color!r}"
            ) from err
    arr = np.asarray(color, dtype=float).ravel()
    if arr.shape not in ((3,), (4,)) or not np.all((arr >= 0.0) & (arr <= 1.0)):
        raise ArgumentError(f"colour: expected 3 or 4 numbers in [0, 1], got {color!r}")
    return arr[:3].copy()


_HEX = "0123456789abcdef"


# ----------------------------------------------------------------------------------------------------
# colours


def link_colors(robot: Any, colors: Any) -> list[np.ndarray]:
    """RGB (3,) in [0, 1] of the base (index 0) and links 1..nb (one per moving joint, mimic joints
    included) from ``colors``: None (the palette), a sequence of nb colours (links 1..nb), or a
    mapping with keys "base", a link index 1..nb or a link name."""
    nb = robot.nb
    out = [to_rgb(BASE_COLOR)]
    out += [to_rgb(PALETTE[i % len(PALETTE)]) for i in range(nb)]
    if colors is None:
        return out
    if isinstance(colors, Mapping):
        for key, c in colors.items():
            out[_body_index(robot, key)] = to_rgb(c)
        return out
    seq = list(colors) if not isinstance(colors, str) else [colors]
    if len(seq) != nb:
        raise ArgumentError(
            f"colors: expected {nb} colours (links 1..{nb}) or a mapping, got {len(seq)}"
        )
    for i, c in enumerate(seq):
        out[i + 1] = to_rgb(c)
    return out


def _body_index(robot: Any, key: Any) -> int:
    """The body (0 the base, i link i) a key of a colour mapping names."""
    names = {link.name: i + 1 for i, link in enumerate(robot.links)}
    names.update({name: i + 1 for i, name in enumerate(robot.link_names)})
    if key == "base" or key == robot.base_name:
        return 0
    if isinstance(key, (int, np.integer)) and 0 <= key <= robot.nb:
        return int(key)
    if key in names:
        return names[key]
    raise ArgumentError(
        f"colors: unknown key {key!r}; expected 'base', 1..{robot.nb} or a link name "
        f"{sorted(names)}"
    )


def face_colors(mesh: Any, rgb_of: list[np.ndarray], materials: bool = True) -> np.ndarray:
    """(M, 3) RGB of each triangle of a :class:`~armlab.viz.mesh.RobotMesh`: its body's colour from
    ``rgb_of`` (:func:`link_colors`), and with ``materials`` the base's shapes of a known material
    in that material's colour (:data:`MATERIAL_COLORS`)."""
    rgb = np.array([rgb_of[b] for b in mesh.link])
    if materials:
        for k in np.flatnonzero(mesh.link == 0):
            if mesh.material[k] in MATERIAL_COLORS:
                rgb[k] = to_rgb(MATERIAL_COLORS[mesh.material[k]])
    return rgb


def display_name(name: str) -> str:
    """A frame, link or joint name as a figure shows it: underscores as spaces (``"end_effector"``
    reads "end effector"); the name users type stays as the model file spells it.

    >>> display_name("end_effector")
    'end effector'
    """
    return " ".join(name.replace("_", " ").split()) or name


def body_names(robot: Any) -> list[str]:
    """The names of the base and links 1..nb for legends, as :func:`display_name` shows them ("link
    i" for an unnamed link)."""
    names = ["base"]
    for i, link in enumerate(robot.links):
        names.append(display_name(link.name) if link.name else f"link {i + 1}")
    return names


# ----------------------------------------------------------------------------------------------------
# shading


def view_vector(elev: float, azim: float) -> np.ndarray:
    """(3,) unit vector from the scene towards a camera at (elev, azim) degrees (mplot3d's
    convention)."""
    e, a = math.radians(elev), math.radians(azim)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def default_light(elev: float, azim: float) -> np.ndarray:
    """(3,) direction towards a key light above the camera at (elev, azim) degrees and to its left."""
    return view_vector(min(elev + 35.0, 80.0), azim - 40.0)


def shade(
    normals: np.ndarray,
    rgb: np.ndarray,
    light: Any,
    view: Any,
    *,
    ambient: float = 0.38,
    diffuse: float = 0.62,
    specular: float = 0.22,
    shininess: float = 28.0,
) -> np.ndarray:
    """Blinn-Phong shading of flat faces: ``rgb (ambient + diffuse max(n.l, 0)) + specular
    max(n.h, 0)^shininess`` with ``h`` the half vector of the light ``l`` and the view ``v``, plus a
    weak fill light from the opposite side so no face is black.

    Args:
        normals: (M, 3) unit outward normals.
        rgb: (M, 3) base colours in [0, 1].
        light: (3,) direction towards the light. view: (3,) direction towards the camera.

    Returns:
        (M, 3) shaded colours in [0, 1].
    """
    lv = np.asarray(light, float)
    lv = lv / np.linalg.norm(lv)
    vv = np.asarray(view, float)
    vv = vv / np.linalg.norm(vv)
    h = lv + vv
    h = h / np.linalg.norm(h)
    fill = np.array([-lv[0], -lv[1], 0.3])
    fill /= np.linalg.norm(fill)
    lam = np.clip(normals @ lv, 0.0, 1.0)
    lam_fill = np.clip(normals @ fill, 0.0, 1.0)
    spec = np.clip(normals @ h, 0.0, 1.0) ** shininess
    intensity = ambient + diffuse * lam + 0.15 * lam_fill
    out = rgb * intensity[:, None] + specular * spec[:, None]
    return np.clip(out, 0.0, 1.0)
