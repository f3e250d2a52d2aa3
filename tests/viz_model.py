"""A small MuJoCo model for the viz tests: every geom type the converter handles, a
collision-only geom (group 3), an unnamed body, a static body and a mocap marker."""

from __future__ import annotations

XML = """
<mujoco model="viz_test">
  <option timestep="0.001"/>
  <asset>
    <hfield name="bumps" nrow="3" ncol="4" size="0.3 0.2 0.05 0.01"
            elevation="0 0.2 0.4 0.6  0.1 0.3 0.5 0.7  0.2 0.4 0.6 1.0"/>
    <mesh name="tet" vertex="0 0 0  0.05 0 0  0 0.05 0  0 0 0.05"/>
    <material name="red" rgba="1 0 0 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="table" pos="0.55 0 0.1">
      <geom name="surface" type="box" size="0.3 0.3 0.1" rgba="0.6 0.4 0.2 1"/>
      <geom name="bumps" type="hfield" hfield="bumps" pos="0 0 0.1"/>
    </body>
    <body name="base">
      <geom name="base_geom" type="cylinder" size="0.06 0.05" pos="0 0 0.05"/>
      <body name="link1" pos="0 0 0.1">
        <joint name="joint1" type="hinge" axis="0 0 1"/>
        <geom name="l1" type="capsule" size="0.04 0.1" pos="0 0 0.1" material="red"/>
        <geom name="l1_col" type="box" size="0.05 0.05 0.1" group="3"/>
        <body name="link2" pos="0 0 0.2">
          <joint name="joint2" type="hinge" axis="0 1 0"/>
          <geom name="l2" type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
          <body pos="0.3 0 0">
            <joint type="hinge" axis="0 1 0"/>
            <geom type="ellipsoid" size="0.03 0.02 0.01"/>
            <geom type="sphere" size="0.02" pos="0.05 0 0"/>
            <geom type="mesh" mesh="tet"/>
          </body>
        </body>
      </body>
    </body>
    <body name="marker1" mocap="true" pos="0.5 0.2 0.3">
      <geom name="marker1" type="sphere" size="0.02" contype="0" conaffinity="0"
            rgba="0 1 0 0.5"/>
    </body>
  </worldbody>
</mujoco>
"""

#: The moving bodies of XML, in id order (body 5 is unnamed).
MOVING = ("link1", "link2", "body5", "marker1")
