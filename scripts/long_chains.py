#!/usr/bin/env python3
"""The two robots of more than 7 joints that cosim's tests use (issue 30:
up to 12 joints), written deterministically:

- robots/panda/panda_rail.urdf: the Franka Panda of robots/panda/panda.urdf
  on a linear axis: a 40 kg carriage on a prismatic `rail_joint` (x, ±1 m)
  under panda_link0, 8 joints with the hand (fingers locked). The Panda's
  elements are copied unchanged.
- robots/snake12/snake12.urdf: a synthetic 12-joint arm: revolute
  joints about z, y and x in turn, three of them about oblique axes, link
  offsets of 0.12-0.3 m with rpy, masses from 2 kg down to 1 kg, 400 N·m per joint, full
  inertia tensors, a fixed tip link.

    python3 scripts/long_chains.py

scripts/pinocchio_fixture.py then gives both their reference values.
"""

import pathlib
import random

ROOT = pathlib.Path(__file__).resolve().parent.parent


def panda_rail() -> str:
    src = (ROOT / "robots/panda/panda.urdf").read_text()
    head, body = src.split('<robot name="panda" xmlns:xacro="http://www.ros.org/wiki/xacro">', 1)
    rail = """<robot name="panda_rail" xmlns:xacro="http://www.ros.org/wiki/xacro">
    <!-- cosim: the linear axis (scripts/long_chains.py); everything below it is robots/panda/panda.urdf unchanged. -->
    <link name="rail">
        <inertial>
            <origin rpy="0 0 0" xyz="0 0 0"/>
            <mass value="120.0"/>
            <inertia ixx="10.0" ixy="0" ixz="0" iyy="40.0" iyz="0" izz="45.0"/>
        </inertial>
    </link>
    <link name="carriage">
        <inertial>
            <origin rpy="0 0 0" xyz="0.0 0.0 -0.05"/>
            <mass value="40.0"/>
            <inertia ixx="0.6" ixy="0" ixz="0" iyy="0.8" iyz="0" izz="1.2"/>
        </inertial>
    </link>
    <joint name="rail_joint" type="prismatic">
        <parent link="rail"/>
        <child link="carriage"/>
        <origin rpy="0 0 0" xyz="0 0 0.1"/>
        <axis xyz="1 0 0"/>
        <limit effort="2000" lower="-1.0" upper="1.0" velocity="1.0"/>
    </joint>
    <joint name="carriage_joint" type="fixed">
        <parent link="carriage"/>
        <child link="panda_link0"/>
        <origin rpy="0 0 0" xyz="0 0 0.05"/>
    </joint>"""
    note = "<!-- cosim: robots/panda/panda.urdf on a linear axis, written by scripts/long_chains.py. -->\n"
    return head.split("\n", 1)[0] + "\n" + note + head.split("\n", 1)[1] + rail + body


def snake12() -> str:
    rng = random.Random(12)
    f = lambda lo, hi: round(rng.uniform(lo, hi), 3)  # noqa: E731
    out = [
        '<?xml version="1.0"?>',
        "<!-- A synthetic 12-joint arm for plant/tests/urdf.rs (issue 30: up to 12 joints),",
        "     written by scripts/long_chains.py. -->",
        '<robot name="snake12">',
        '  <link name="base_link">',
        '    <inertial><mass value="8.0"/><inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial>',
        "  </link>",
    ]
    axes = ["0 0 1", "0 1 0", "1 0 0"]
    oblique = {4: "0.3 1 0.2", 7: "1 -0.4 0.5", 10: "0.2 0.3 1"}
    parent = "base_link"
    for i in range(1, 13):
        mass = round(2.0 - 1.0 * (i - 1) / 11, 3)
        axis = oblique.get(i, axes[(i - 1) % 3])
        xyz = f"{f(-0.03, 0.03)} {f(-0.03, 0.03)} {f(0.12, 0.3)}" if i > 1 else "0 0 0.2"
        rpy = f"{f(-0.3, 0.3)} {f(-0.3, 0.3)} {f(-0.3, 0.3)}"
        ix, iy, iz = (round(mass * rng.uniform(0.02, 0.03), 5) for _ in range(3))
        ixy, ixz, iyz = (round(mass * rng.uniform(-0.0008, 0.0008), 6) for _ in range(3))
        com = f"{f(-0.02, 0.02)} {f(-0.02, 0.02)} {f(0.04, 0.12)}"
        out += [
            f'  <joint name="j{i}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="l{i}"/>',
            f'    <origin xyz="{xyz}" rpy="{rpy}"/>',
            f'    <axis xyz="{axis}"/>',
            '    <limit lower="-2.8" upper="2.8" effort="400" velocity="2.0"/>',
            "  </joint>",
            f'  <link name="l{i}">',
            "    <inertial>",
            f'      <origin xyz="{com}" rpy="{f(-0.5, 0.5)} {f(-0.5, 0.5)} {f(-0.5, 0.5)}"/>',
            f'      <mass value="{mass}"/>',
            f'      <inertia ixx="{ix}" ixy="{ixy}" ixz="{ixz}" iyy="{iy}" iyz="{iyz}" izz="{iz}"/>',
            "    </inertial>",
            "  </link>",
        ]
        parent = f"l{i}"
    out += [
        '  <joint name="tip_joint" type="fixed">',
        '    <parent link="l12"/>',
        '    <child link="tip"/>',
        '    <origin xyz="0 0 0.1" rpy="0 0 0"/>',
        "  </joint>",
        '  <link name="tip"/>',
        "</robot>",
    ]
    return "\n".join(out) + "\n"


def main() -> None:
    for path, text in [("robots/panda/panda_rail.urdf", panda_rail()), ("robots/snake12/snake12.urdf", snake12())]:
        (ROOT / path).write_text(text)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
