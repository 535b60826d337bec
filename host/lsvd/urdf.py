"""``lsvd.urdf``: a robot description (URDF or xacro) read into the six-joint chain the
firmware models, as a product of exponentials at q = 0.

The URDF is parsed by yourdfpy (pure Python, no ROS, and not the parser Pinocchio uses, so the
tests that compare with Pinocchio compare two readings of the file); xacro files are expanded
by the ``xacro`` package after their ``$(find PKG)`` references are resolved (``packages``, or a
directory of that name beside the file's ancestors). The chain runs from ``base_link`` (default:
the tree's root) to ``tip_link`` (default: ``tool0``, ROS-Industrial's flange, or the single
leaf); fixed joints between are folded into their neighbours. A joint's value is the URDF's own:
every joint's axis and a point on it are expressed in the base link's frame with all joints at
zero, so the exponentials reproduce the URDF's forward kinematics for the same q.

Every refusal is a :class:`DescriptionError` whose message is one line that says what is wrong
and where.
"""

from __future__ import annotations

import io
import math
import re
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import UsageError
from .robotfile import FileJoint as Joint

ArrayF = npt.NDArray[np.float64]

ORIGIN_MAX = 100.0
"""An origin farther than this (m) from its parent is refused: no arm of the family is larger."""

CONTINUOUS_RANGE = 2.0 * math.pi
"""The limits a ``continuous`` joint gets (+-, rad): the firmware needs finite limits."""


class DescriptionError(UsageError, ValueError):
    """A robot description that cannot be used; the message says what and where."""


@dataclass(frozen=True)
class Chain:
    """The moving joints from ``base_link`` to ``tip_link`` and the tip's frame at q = 0."""

    name: str
    base_link: str
    tip_link: str
    joints: tuple[Joint, ...]
    flange: tuple[tuple[float, ...], ...]  # 4x4, the tip link in the base link at q = 0

    def flange_matrix(self) -> ArrayF:
        return np.array(self.flange, dtype=np.float64)


def read(
    path: str | Path,
    *,
    base_link: str | None = None,
    tip_link: str | None = None,
    packages: Mapping[str, str | Path] | None = None,
) -> Chain:
    """The chain of the description at ``path`` (``.urdf``, or ``.xacro``/``.urdf.xacro``)."""
    p = Path(path)
    if not p.is_file():
        raise DescriptionError(f"{p}: no such file")
    text = expand_xacro(p, packages or {}) if ".xacro" in p.suffixes else _read_text(p)
    return chain_of(parse(text, str(p)), base_link=base_link, tip_link=tip_link, source=str(p))


def _read_text(p: Path) -> str:
    try:
        return p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise DescriptionError(f"{p}: cannot be read: {e}") from None


def _urdf_extra() -> tuple[Any, Any]:
    try:
        import yourdfpy
        from lxml import etree
    except ImportError:
        raise DescriptionError(
            "reading URDF needs the urdf extra: pip install 'lsvd[urdf]'"
        ) from None
    return yourdfpy, etree


def parse(text: str, source: str = "<urdf>") -> Any:
    """The yourdfpy model of a URDF text; a DescriptionError for XML or URDF that is malformed."""
    yourdfpy, etree = _urdf_extra()

    try:
        root = etree.fromstring(text.encode("utf-8"))
    except etree.XMLSyntaxError as e:
        raise DescriptionError(f"{source}: not well-formed XML: {e}") from None
    if root.tag != "robot":
        raise DescriptionError(f"{source}: the root element is <{root.tag}>, not <robot>")
    _check_numbers(root, source)
    try:
        return yourdfpy.URDF.load(
            io.BytesIO(text.encode("utf-8")),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        ).robot
    except Exception as e:  # yourdfpy raises what its parsing meets: name it, one line
        raise DescriptionError(f"{source}: not a URDF yourdfpy reads: {e}") from None


_NUMBER_ATTRIBUTES = {"origin": ("xyz", "rpy"), "axis": ("xyz",)}


def _check_numbers(root: Any, source: str) -> None:
    """Every joint's origin and axis: three finite numbers, an origin within ORIGIN_MAX."""
    for joint in root.iter("joint"):
        name = joint.get("name", "?")
        for tag, attrs in _NUMBER_ATTRIBUTES.items():
            element = joint.find(tag)
            if element is None:
                continue
            for attr in attrs:
                words = element.get(attr)
                if words is None:
                    continue
                try:
                    values = [float(w) for w in words.split()]
                except ValueError:
                    values = []
                if len(values) != 3 or not all(math.isfinite(v) for v in values):
                    raise DescriptionError(
                        f"{source}: joint {name!r}: <{tag} {attr}={words!r}> is not 3 finite "
                        "numbers"
                    )
                if tag == "origin" and attr == "xyz" and max(map(abs, values)) > ORIGIN_MAX:
                    raise DescriptionError(
                        f"{source}: joint {name!r}: origin {words!r} is more than "
                        f"{ORIGIN_MAX:g} m from its parent link"
                    )


def chain_of(
    robot: Any, *, base_link: str | None, tip_link: str | None, source: str = "<urdf>"
) -> Chain:
    """The chain between two links of a parsed URDF (yourdfpy's ``Robot``)."""
    links = [link.name for link in robot.links]
    parent_of: dict[str, Any] = {}
    for j in robot.joints:
        for end in (j.parent, j.child):
            if end not in links:
                raise DescriptionError(f"{source}: joint {j.name!r} names unknown link {end!r}")
        if j.child in parent_of:
            raise DescriptionError(
                f"{source}: link {j.child!r} is the child of two joints "
                f"({parent_of[j.child].name!r} and {j.name!r}): a loop, not a tree"
            )
        parent_of[j.child] = j
    base = base_link or _root(links, parent_of, source)
    tip = tip_link or _default_tip(robot, links, source)
    for role, name in (("base", base), ("tip", tip)):
        if name not in links:
            raise DescriptionError(
                f"{source}: unknown {role} link {name!r} (links: {', '.join(links)})"
            )
    path = _path(base, tip, parent_of, source)
    return _exponentials(robot.name, base, tip, path, source)


def _root(links: list[str], parent_of: Mapping[str, Any], source: str) -> str:
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise DescriptionError(
            f"{source}: {len(roots)} root links ({', '.join(roots)}): not a tree"
        )
    return roots[0]


def _default_tip(robot: Any, links: list[str], source: str) -> str:
    if "tool0" in links:
        return "tool0"
    parents = {j.parent for j in robot.joints}
    leaves = [name for name in links if name not in parents]
    if len(leaves) != 1:
        raise DescriptionError(
            f"{source}: no link tool0 and {len(leaves)} leaf links ({', '.join(leaves)}): "
            "name the flange with --tip-link"
        )
    return leaves[0]


def _path(base: str, tip: str, parent_of: Mapping[str, Any], source: str) -> list[Any]:
    """The joints from base to tip, walking up from the tip."""
    path = []
    link = tip
    seen = {tip}
    while link != base:
        joint = parent_of.get(link)
        if joint is None:
            raise DescriptionError(f"{source}: link {tip!r} is not below link {base!r}")
        path.append(joint)
        link = joint.parent
        if link in seen:
            raise DescriptionError(f"{source}: the joints above link {tip!r} form a loop")
        seen.add(link)
    return path[::-1]


def _origin(joint: Any) -> ArrayF:
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=np.float64)


def _exponentials(name: str, base: str, tip: str, path: list[Any], source: str) -> Chain:
    moving = [j for j in path if j.type != "fixed"]
    if len(moving) != 6:
        raise DescriptionError(
            f"{source}: {len(moving)} moving joints between {base} and {tip}, the firmware's arms "
            f"have 6 ({', '.join(j.name for j in moving) or 'none'})"
        )
    T = np.eye(4)
    joints = []
    for j in path:
        T = T @ _origin(j)
        if j.type == "fixed":
            continue
        joints.append(_joint(j, T, source))
    return Chain(name, base, tip, tuple(joints), tuple(tuple(float(x) for x in r) for r in T))


def _joint(j: Any, T: ArrayF, source: str) -> Joint:
    if j.type not in ("revolute", "continuous", "prismatic"):
        raise DescriptionError(
            f"{source}: joint {j.name!r} is {j.type}: the firmware moves only "
            "revolute and prismatic joints"
        )
    if getattr(j, "mimic", None) is not None:
        raise DescriptionError(
            f"{source}: joint {j.name!r} mimics another: not an independent joint"
        )
    axis = np.array([1.0, 0.0, 0.0] if j.axis is None else j.axis, dtype=np.float64)
    norm = float(np.linalg.norm(axis))
    if not norm > 1e-9:
        raise DescriptionError(f"{source}: joint {j.name!r} has a zero axis")
    lower, upper, velocity = _limits(j, source)
    world_axis = T[:3, :3] @ (axis / norm)
    return Joint(
        name=j.name,
        prismatic=j.type == "prismatic",
        axis=_vec(world_axis / np.linalg.norm(world_axis)),
        point=_vec(T[:3, 3]),
        lower=lower,
        upper=upper,
        velocity=velocity,
    )


def _limits(j: Any, source: str) -> tuple[float, float, float]:
    limit = j.limit
    if j.type == "continuous":
        lower, upper = -CONTINUOUS_RANGE, CONTINUOUS_RANGE
    elif limit is None or limit.lower is None or limit.upper is None:
        raise DescriptionError(f"{source}: joint {j.name!r} has no <limit lower= upper=>")
    else:
        lower, upper = float(limit.lower), float(limit.upper)
    velocity = float("nan") if limit is None or limit.velocity is None else float(limit.velocity)
    if not (math.isfinite(lower) and math.isfinite(upper)):
        raise DescriptionError(f"{source}: joint {j.name!r}: limits {lower}, {upper} not finite")
    if lower > upper:
        raise DescriptionError(
            f"{source}: joint {j.name!r}: lower limit {lower:g} is above upper limit {upper:g}"
        )
    if not (math.isfinite(velocity) and velocity > 0.0):
        raise DescriptionError(
            f"{source}: joint {j.name!r}: <limit velocity=> must be a number > 0, got {velocity:g}"
        )
    return lower, upper, velocity


def _vec(v: npt.ArrayLike) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=np.float64)
    return (float(a[0]), float(a[1]), float(a[2]))


_FIND = re.compile(r"\$\(find ([A-Za-z0-9_\-]+)\)")


def expand_xacro(path: Path, packages: Mapping[str, str | Path]) -> str:
    """The URDF text of a xacro file. ``$(find PKG)`` needs ROS's package index, which is not
    here: every package the file and its includes name is resolved (``packages``, else a
    directory named PKG in the file's ancestors or their children), copied into a temporary
    tree with the references replaced by paths, and expanded there.
    """
    try:
        import xacro
    except ImportError:
        raise DescriptionError(
            "reading xacro needs the urdf extra: pip install 'lsvd[urdf]'"
        ) from None

    with tempfile.TemporaryDirectory(prefix="lsvd-xacro-") as tmp:
        resolved: dict[str, Path] = {}
        top = _mirror_file(path, Path(tmp), packages, resolved)
        try:
            doc = xacro.process_file(str(top))
        except Exception as e:  # xacro raises its own and XML errors: one line names them
            raise DescriptionError(f"{path}: xacro cannot expand it: {e}") from None
        return str(doc.toprettyxml(indent="  "))


def _mirror_file(
    path: Path, tmp: Path, packages: Mapping[str, str | Path], resolved: dict[str, Path]
) -> Path:
    text = _read_text(path)
    for pkg in set(_FIND.findall(text)):
        if pkg not in resolved:
            resolved[pkg] = _mirror_package(pkg, path, tmp, packages, resolved)
    out = tmp / "top" / path.name
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(_FIND.sub(lambda m: str(resolved[m.group(1)]), text), encoding="utf-8")
    return out


def _mirror_package(
    pkg: str, near: Path, tmp: Path, packages: Mapping[str, str | Path], resolved: dict[str, Path]
) -> Path:
    src = Path(packages[pkg]) if pkg in packages else _find_package(pkg, near)
    if src is None or not src.is_dir():
        raise DescriptionError(
            f"{near}: $(find {pkg}): package not found; give --package {pkg}=DIR"
        )
    dst = tmp / "packages" / pkg
    resolved[pkg] = dst
    for f in src.rglob("*"):
        if f.is_file() and (f.suffix in (".xacro", ".urdf") or f.name.endswith(".urdf.xacro")):
            target = dst / f.relative_to(src)
            target.parent.mkdir(parents=True, exist_ok=True)
            text = _read_text(f)
            for inner in set(_FIND.findall(text)) - set(resolved):
                resolved[inner] = _mirror_package(inner, f, tmp, packages, resolved)
            target.write_text(_FIND.sub(lambda m: str(resolved[m.group(1)]), text), "utf-8")
    if not dst.exists():
        dst.mkdir(parents=True)
    return dst


def _find_package(pkg: str, near: Path) -> Path | None:
    for ancestor in list(near.resolve().parents)[:5]:
        for candidate in (ancestor / pkg, *ancestor.glob(f"*/{pkg}")):
            if candidate.is_dir():
                return candidate
    return None
