"""run/constraints.txt, the versions run/setup pins the venv to: each of
pyproject.toml's requirements (dependencies and extras) is pinned there, once,
to a version its range admits (else run/setup's pip would refuse the pair, or
a range raised in pyproject would go untested against the pins)."""
from __future__ import annotations

import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]


def pins() -> dict[str, Version]:
    found: dict[str, Version] = {}
    for line in (ROOT / "run" / "constraints.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if not line:
            continue
        name, sep, version = line.partition("==")
        assert sep, f"not a pin: {line!r}"
        key = canonicalize_name(name)
        assert key not in found, f"{name} pinned twice"
        found[key] = Version(version)
    return found


def requirements() -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    texts = list(project["dependencies"])
    for extra in project["optional-dependencies"].values():
        texts += extra
    return [Requirement(t) for t in texts]


def test_every_requirement_of_pyproject_is_pinned_within_its_range():
    pinned = pins()
    for req in requirements():
        key = canonicalize_name(req.name)
        assert key in pinned, f"{req.name} is not pinned in run/constraints.txt"
        assert req.specifier.contains(pinned[key]), f"{req.name}=={pinned[key]} is outside pyproject's {req}"


def test_the_build_tools_of_h5py_and_psph_are_pinned():
    # h5py is built without build isolation against the venv's Cython and
    # pkgconfig, psph's editable install against its setuptools (run/setup)
    build = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]["requires"]
    pinned = pins()
    for name in ("Cython", "pkgconfig", "wheel"):
        assert canonicalize_name(name) in pinned, name
    for text in build:
        req = Requirement(text)
        assert req.specifier.contains(pinned[canonicalize_name(req.name)]), text
