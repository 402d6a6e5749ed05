#!/usr/bin/env python3
"""Copies the UR5 and Franka Panda URDFs of the example-robot-data package
(PyPI: `pip install example-robot-data`) into robots/, without the
<visual> and <collision> elements that reference package:// meshes.

The meshes play no part in the dynamics and are not in this repository;
everything else (links, joints, inertials, limits, gazebo and transmission
tags) is kept byte for byte. Each copy gets a comment saying so (the
Apache-2.0 licence of the Panda file asks for a notice of changes).

    python3 scripts/import_robots.py
"""

import pathlib
import re
import sys
import sysconfig
from importlib import metadata

ROBOTS = {
    "ur5/ur5_robot.urdf": "ur_description/urdf/ur5_robot.urdf",
    "panda/panda.urdf": "panda_description/urdf/panda.urdf",
}
LICENCES = {"panda/LICENSE": "panda_description/LICENSE"}

BLOCK = re.compile(r"[ \t]*<(visual|collision)\b[^>]*>.*?</\1>[ \t]*\n", re.S)


def strip_meshes(text: str) -> tuple[str, int]:
    removed = 0

    def drop(m: re.Match) -> str:
        nonlocal removed
        if "package://" in m.group(0):
            removed += 1
            return ""
        return m.group(0)

    return BLOCK.sub(drop, text), removed


def main() -> int:
    version = metadata.version("example-robot-data")
    src = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
    out = pathlib.Path(__file__).resolve().parent.parent / "robots"
    for dst, rel in ROBOTS.items():
        text = (src / rel).read_text()
        stripped, n = strip_meshes(text)
        assert "package://" not in stripped, f"{rel}: a mesh reference is left"
        note = (
            f"<!-- cosim: copied from example-robot-data {version} (robots/{rel}) by "
            f"scripts/import_robots.py; {n} <visual>/<collision> elements that referenced "
            "package:// meshes were removed, nothing else changed. See robots/README.md. -->\n"
        )
        # The note goes after the XML declaration, which must come first.
        head, sep, rest = stripped.partition("?>\n")
        stripped = head + sep + note + rest if sep else note + stripped
        (out / dst).write_text(stripped)
        print(f"robots/{dst}: {n} mesh elements removed")
    for dst, rel in LICENCES.items():
        (out / dst).write_text((src / rel).read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
