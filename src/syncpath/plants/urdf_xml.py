"""URDF text, read and checked before Pinocchio parses it.

Pinocchio's URDF parser (urdfdom) accepts some broken files silently (a ``nan`` mass drops
the link's inertia), reports others only as C++ ``Error:`` lines on the process's stderr,
and crashes with a segmentation fault on a few (a link with two parents). So
:func:`read_xml` reads the file itself first and checks what the URDF format requires: an
XML ``<robot>``, unique names, known links, one tree, finite numbers, non-negative masses,
positive semi-definite inertias, non-zero axes and ordered limits. Every problem is a
:class:`UrdfError` naming the setting (``urdf``) and what was expected.
:func:`captured_stderr` and :func:`urdfdom_errors` turn what urdfdom prints into such a
message.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["JointInfo", "UrdfError", "captured_stderr", "read_xml", "suggest",
           "urdfdom_errors"]


class UrdfError(ValueError):
    """A URDF or its use does not fit; ``field`` names the setting concerned.

    Parameters
    ----------
    field : str
        The setting ("urdf", "joints[2]", "end_effector", "locked_joints.x", ...).
    detail : str
        What is wrong and what was expected.
    """

    def __init__(self, field: str, detail: str) -> None:
        self.field = field
        self.detail = detail
        super().__init__(f"{field}: {detail}")


@dataclass(frozen=True)
class JointInfo:
    name: str
    kind: str  # "revolute", "continuous", "prismatic", "fixed", "floating", "planar", ...
    mimic: str | None


#: Joint types of the URDF specification.
_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_XACRO_NS = "{http://www.ros.org/wiki/xacro}"


def _numbers(el: ET.Element | None, attr: str, n: int, where: str, name: str,
             default: str | None = None) -> np.ndarray | None:
    """The ``n`` finite numbers of an attribute (None when the element or attribute is absent)."""
    if el is None:
        return None
    text = el.get(attr, default)
    if text is None:
        return None
    try:
        vals = np.array([float(v) for v in text.split()], dtype=float)
    except ValueError:
        vals = np.empty(0)
        ok = False
    else:
        ok = len(vals) == n and bool(np.all(np.isfinite(vals)))
    if not ok:
        what = "a finite number" if n == 1 else f"{n} finite numbers"
        raise UrdfError("urdf", f"{where} {name!r}: <{el.tag} {attr}=\"{text}\"> is not {what}")
    return vals


def _check_inertial(link: ET.Element, name: str) -> None:
    inertial = link.find("inertial")
    if inertial is None:
        return
    _numbers(inertial.find("origin"), "xyz", 3, "link", name)
    _numbers(inertial.find("origin"), "rpy", 3, "link", name)
    mass = _numbers(inertial.find("mass"), "value", 1, "link", name)
    if mass is not None and mass[0] < 0.0:
        raise UrdfError("urdf", f"link {name!r} has a negative mass {mass[0]:g} kg; expected a "
                        "mass >= 0")
    el = inertial.find("inertia")
    if el is None:
        return
    v = {}
    for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
        x = _numbers(el, k, 1, "link", name, "0")
        v[k] = 0.0 if x is None else float(x[0])
    inertia = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                        [v["ixz"], v["iyz"], v["izz"]]])
    eig = np.linalg.eigvalsh(inertia)
    if eig[0] < -1e-9 * max(float(np.max(np.abs(eig))), 1e-300):
        raise UrdfError("urdf", f"link {name!r} has an inertia matrix that is not positive "
                        f"semi-definite (principal moments {', '.join(f'{e:.3g}' for e in eig)} "
                        "kg m^2); expected the inertia of a rigid body about its centre of mass")


def _check_tree(root: ET.Element, path: Path) -> None:
    """The structure URDF requires: unique names, known links, one parent each, one tree.

    Pinocchio's parser crashes (segmentation fault) on some of these (a link with two
    parents, a kinematic loop), so they are checked first.
    """
    links: list[str] = []
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise UrdfError("urdf", f"{path.name}: a <link> without a name")
        if name in links:
            raise UrdfError("urdf", f"{path.name}: link {name!r} is defined twice")
        links.append(name)
        _check_inertial(link, name)
    if not links:
        raise UrdfError("urdf", f"{path.name} has no <link>; expected a robot description")
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {}
    names: set[str] = set()
    for j in root.findall("joint"):
        name, kind = j.get("name"), j.get("type")
        if not name:
            raise UrdfError("urdf", f"{path.name}: a <joint> without a name")
        if name in names:
            raise UrdfError("urdf", f"{path.name}: joint {name!r} is defined twice")
        names.add(name)
        if kind not in _JOINT_TYPES:
            raise UrdfError("urdf", f"joint {name!r} has an unknown type {kind!r} (expected "
                            f"one of {', '.join(_JOINT_TYPES)})"
                            f"{suggest(kind or '', _JOINT_TYPES)}")
        ends = []
        for tag in ("parent", "child"):
            el = j.find(tag)
            link = None if el is None else el.get("link")
            if link is None:
                raise UrdfError("urdf", f"joint {name!r} has no <{tag} link=...>")
            if link not in links:
                raise UrdfError("urdf", f"joint {name!r}: its {tag} link {link!r} is not "
                                f"defined{suggest(link, links)}")
            ends.append(link)
        parent, child = ends
        if child in parent_of:
            raise UrdfError("urdf", f"link {child!r} is the child of two joints "
                            f"({parent_of[child]!r} and {name!r}); a URDF is a tree (closed "
                            "kinematic loops are not supported)")
        parent_of[child] = name
        children.setdefault(parent, []).append(child)
        _numbers(j.find("origin"), "xyz", 3, "joint", name)
        _numbers(j.find("origin"), "rpy", 3, "joint", name)
        if kind in ("revolute", "continuous", "prismatic"):
            axis = _numbers(j.find("axis"), "xyz", 3, "joint", name)
            if axis is not None and float(np.linalg.norm(axis)) < 1e-12:
                raise UrdfError("urdf", f"joint {name!r} has a zero axis (<axis xyz=\"0 0 0\">); "
                                "expected a direction")
        if kind in ("revolute", "prismatic"):
            lim = j.find("limit")
            lo = _numbers(lim, "lower", 1, "joint", name, "0")
            hi = _numbers(lim, "upper", 1, "joint", name, "0")
            if lo is not None and hi is not None and lo[0] > hi[0]:
                raise UrdfError("urdf", f"joint {name!r} has its lower limit {lo[0]:g} above "
                                f"its upper limit {hi[0]:g}")
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        if not roots:
            raise UrdfError("urdf", f"{path.name} has no root link (every link is a child: a "
                            "closed kinematic loop)")
        raise UrdfError("urdf", f"{path.name} has {len(roots)} root links "
                        f"({', '.join(repr(r) for r in roots[:4])}); expected one tree (join "
                        "them with a fixed joint)")
    seen, todo = {roots[0]}, [roots[0]]
    while todo:
        for c in children.get(todo.pop(), ()):
            if c not in seen:
                seen.add(c)
                todo.append(c)
    loose = [n for n in links if n not in seen]
    if loose:
        raise UrdfError("urdf", f"links {', '.join(repr(n) for n in loose[:4])} form a closed "
                        "kinematic loop (not reachable from the root link); expected a tree")


def read_xml(path: Path) -> dict[str, JointInfo]:
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise UrdfError("urdf", f"file not found: {path}") from None
    except IsADirectoryError:
        raise UrdfError("urdf", f"{path} is a directory, expected a URDF file") from None
    except OSError as exc:
        raise UrdfError("urdf", f"cannot read {path}: {exc.strerror or exc}") from None
    if not text.strip():
        raise UrdfError("urdf", f"{path} is empty, expected a URDF file")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        hint = (" (an unexpanded xacro file? run xacro on it first)"
                if b"xacro" in text else "")
        raise UrdfError("urdf", f"{path} is not valid XML: {exc}{hint}") from None
    if root.tag != "robot":
        raise UrdfError("urdf", f"{path} is not a URDF (root element <{root.tag}>, expected "
                        "<robot>)")
    if any(el.tag.startswith(_XACRO_NS) for el in root.iter()):
        raise UrdfError("urdf", f"{path} is a xacro file (it has <xacro:...> elements); expand "
                        "it to a URDF first (xacro FILE > robot.urdf)")
    _check_tree(root, path)
    joints: dict[str, JointInfo] = {}
    for j in root.findall("joint"):
        name = j.get("name")
        if name is None or j.get("type") is None:
            continue
        mimic = j.find("mimic")
        joints[name] = JointInfo(name, j.get("type", ""),
                                  None if mimic is None else mimic.get("joint", "?"))
    return joints


@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Collect what C++ libraries (urdfdom) print on the process's stderr (file descriptor 2).

    The text is appended to the yielded list at exit; when descriptor 2 cannot be
    redirected, nothing is collected.
    """
    out: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        yield out
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


def urdfdom_errors(text: str) -> list[str]:
    """urdfdom's messages ("Error:   what\n  at line N in file.cpp"), one line each."""
    return [" ".join(line.split(":", 1)[1].split()) for line in text.splitlines()
            if line.lstrip().startswith("Error:") and ":" in line]


def suggest(word: str, options: Sequence[str]) -> str:
    import difflib

    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f'; did you mean "{close[0]}"?' if close else ""
