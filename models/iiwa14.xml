<!--
  KUKA LBR iiwa 14 R820, primitive geometry (no meshes are available offline).

  Kinematics, masses, centres of mass and diagonal inertias: the public body table of the iiwa 14
  (MuJoCo Menagerie kuka_iiwa_14 / Drake URDF numbers). Every joint is a hinge about its body's local z;
  at q = 0 the world axes are z, +y, z, -y, z, +y, z. d1 = 0.36, d3 = 0.42, d5 = 0.40, flange 0.126 m.
  Joint ranges +-170/120/170/120/170/120/175 deg (in radians below), spec torque limits
  320/320/176/176/110/40/40 N m as motor ctrlrange (velocity limits live in wiping/scene/robots.py).
  Joint damping 0.3 N m s/rad and armature 0.1 kg m^2: small values that stand in for the reflected motor
  inertia and keep implicitfast well conditioned; they are not identified.
  Visual geoms: class "visual" (group 2, no contacts); collision capsules: class "collision" (group 3,
  contype 2 / conaffinity 0: they touch the table, never each other or the tool).
-->
<mujoco model="iiwa14">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast"/>

  <default>
    <default class="iiwa">
      <material specular="0.4" shininess="0.3"/>
      <joint axis="0 0 1" damping="0.3" armature="0.1"/>
      <site size="0.005" group="4" rgba="0.9 0.1 0.1 1"/>
      <default class="joint1">
        <joint range="-2.96706 2.96706"/>
        <motor ctrlrange="-320 320"/>
      </default>
      <default class="joint2">
        <joint range="-2.0944 2.0944"/>
        <motor ctrlrange="-320 320"/>
      </default>
      <default class="joint3">
        <joint range="-2.96706 2.96706"/>
        <motor ctrlrange="-176 176"/>
      </default>
      <default class="joint4">
        <joint range="-2.0944 2.0944"/>
        <motor ctrlrange="-176 176"/>
      </default>
      <default class="joint5">
        <joint range="-2.96706 2.96706"/>
        <motor ctrlrange="-110 110"/>
      </default>
      <default class="joint6">
        <joint range="-2.0944 2.0944"/>
        <motor ctrlrange="-40 40"/>
      </default>
      <default class="joint7">
        <joint range="-3.05433 3.05433"/>
        <motor ctrlrange="-40 40"/>
      </default>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="collision">
        <geom group="3" contype="2" conaffinity="0" density="0" rgba="0.5 0.5 0.9 0.4"/>
      </default>
    </default>
  </default>

  <asset>
    <material class="iiwa" name="iiwa_orange" rgba="0.96 0.45 0.02 1"/>
    <material class="iiwa" name="iiwa_grey" rgba="0.42 0.43 0.45 1"/>
    <material class="iiwa" name="iiwa_dark" rgba="0.15 0.15 0.16 1"/>
    <material class="iiwa" name="iiwa_silver" rgba="0.72 0.73 0.75 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="iiwa">
      <inertial pos="-0.1 0 0.07" mass="5" diaginertia="0.05 0.06 0.03"/>
      <geom class="visual" type="cylinder" fromto="0 0 0 0 0 0.11" size="0.11" material="iiwa_grey"/>
      <geom class="visual" type="box" pos="-0.12 0 0.05" size="0.05 0.06 0.045" material="iiwa_dark"/>
      <geom class="visual" type="cylinder" fromto="0 0 0.11 0 0 0.1575" size="0.085" material="iiwa_orange"/>
      <geom class="collision" type="cylinder" fromto="0 0 0 0 0 0.15" size="0.11"/>
      <body name="link1" pos="0 0 0.1575">
        <inertial pos="0 -0.03 0.12" mass="5.76" diaginertia="0.0333 0.033 0.0123"/>
        <joint name="joint1" class="joint1"/>
        <geom class="visual" type="cylinder" fromto="0 0 -0.005 0 0 0.025" size="0.086" material="iiwa_grey"/>
        <geom class="visual" type="capsule" fromto="0 0 0.03 0 0 0.2025" size="0.072" material="iiwa_orange"/>
        <geom class="collision" type="capsule" fromto="0 0 0.03 0 0 0.2025" size="0.07"/>
        <body name="link2" pos="0 0 0.2025" quat="0 0 1 1">
          <inertial pos="0.0003 0.059 0.042" mass="6.35" diaginertia="0.0305 0.0304 0.011"/>
          <joint name="joint2" class="joint2"/>
          <geom class="visual" type="cylinder" fromto="0 0 -0.078 0 0 0.078" size="0.078" material="iiwa_grey"/>
          <geom class="visual" type="cylinder" fromto="0 0 -0.082 0 0 0.082" size="0.035" material="iiwa_dark"/>
          <geom class="visual" type="capsule" fromto="0 0.03 0 0 0.18 0" size="0.068" material="iiwa_orange"/>
          <geom class="collision" type="capsule" fromto="0 0 0 0 0.18 0" size="0.07"/>
          <body name="link3" pos="0 0.2045 0" quat="0 0 1 1">
            <inertial pos="0 0.03 0.13" mass="3.5" diaginertia="0.025 0.0238 0.0076"/>
            <joint name="joint3" class="joint3"/>
            <geom class="visual" type="cylinder" fromto="0 0 -0.01 0 0 0.02" size="0.072" material="iiwa_grey"/>
            <geom class="visual" type="capsule" fromto="0 0 0.025 0 0 0.2155" size="0.063" material="iiwa_orange"/>
            <geom class="collision" type="capsule" fromto="0 0 0.025 0 0 0.2155" size="0.062"/>
            <body name="link4" pos="0 0 0.2155" quat="1 1 0 0">
              <inertial pos="0 0.067 0.034" mass="3.5" diaginertia="0.017 0.0164 0.006"/>
              <joint name="joint4" class="joint4"/>
              <geom class="visual" type="cylinder" fromto="0 0 -0.07 0 0 0.07" size="0.068" material="iiwa_grey"/>
              <geom class="visual" type="cylinder" fromto="0 0 -0.074 0 0 0.074" size="0.03" material="iiwa_dark"/>
              <geom class="visual" type="capsule" fromto="0 0.03 0 0 0.16 0" size="0.06" material="iiwa_orange"/>
              <geom class="collision" type="capsule" fromto="0 0 0 0 0.16 0" size="0.062"/>
              <body name="link5" pos="0 0.1845 0" quat="0 0 1 1">
                <inertial pos="0.0001 0.021 0.076" mass="3.5" diaginertia="0.01 0.0087 0.00449"/>
                <joint name="joint5" class="joint5"/>
                <geom class="visual" type="cylinder" fromto="0 0 -0.01 0 0 0.02" size="0.064" material="iiwa_grey"/>
                <geom class="visual" type="capsule" fromto="0 0 0.025 0 0 0.2155" size="0.055" material="iiwa_orange"/>
                <geom class="collision" type="capsule" fromto="0 0 0.025 0 0 0.2155" size="0.055"/>
                <body name="link6" pos="0 0 0.2155" quat="1 1 0 0">
                  <inertial pos="0 0.0006 0.0004" mass="1.8" diaginertia="0.0049 0.0047 0.0036"/>
                  <joint name="joint6" class="joint6"/>
                  <geom class="visual" type="cylinder" fromto="0 0 -0.062 0 0 0.062" size="0.062" material="iiwa_grey"/>
                  <geom class="visual" type="cylinder" fromto="0 0 -0.066 0 0 0.066" size="0.026" material="iiwa_dark"/>
                  <geom class="visual" type="capsule" fromto="0 0.02 0 0 0.06 0" size="0.05" material="iiwa_orange"/>
                  <geom class="collision" type="capsule" fromto="0 0 -0.04 0 0 0.04" size="0.062"/>
                  <body name="link7" pos="0 0.081 0" quat="0 0 1 1">
                    <inertial pos="0 0 0.02" mass="1.2" diaginertia="0.001 0.001 0.001"/>
                    <joint name="joint7" class="joint7"/>
                    <geom class="visual" type="cylinder" fromto="0 0 -0.01 0 0 0.03" size="0.05" material="iiwa_grey"/>
                    <geom class="visual" type="cylinder" fromto="0 0 0.03 0 0 0.045" size="0.04" material="iiwa_silver"/>
                    <geom class="collision" type="cylinder" fromto="0 0 -0.01 0 0 0.045" size="0.05"/>
                    <site name="attachment_site" pos="0 0 0.045"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor class="joint1" name="actuator1" joint="joint1"/>
    <motor class="joint2" name="actuator2" joint="joint2"/>
    <motor class="joint3" name="actuator3" joint="joint3"/>
    <motor class="joint4" name="actuator4" joint="joint4"/>
    <motor class="joint5" name="actuator5" joint="joint5"/>
    <motor class="joint6" name="actuator6" joint="joint6"/>
    <motor class="joint7" name="actuator7" joint="joint7"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0.4049 0 -1.4446 0 1.2921 0" ctrl="0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
