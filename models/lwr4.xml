<!--
  KUKA LWR 4+ (the paper's robot), primitive geometry.

  Kinematics from the published DH numbers: d1 = 0.3105, d3 = 0.40, d5 = 0.39, d7 = 0.078 m,
  all a = 0, twists of +-pi/2, written here as an equivalent chain of body frames that are all aligned with
  the world at q = 0, each hinge given by its axis: z, -y, z, +y, z, -y, z. Joint 1, 3, 5 and 7 sit at
  convenient heights on their (vertical) axes; joints 2, 4 and 6 at the DH heights 0.3105, 0.7105 and
  1.1005 m; the flange (attachment_site) at 1.1785 m.
  Ranges +-170/120 deg alternating (in radians), spec torque limits 176/176/100/100/100/38/38 N m.
  Masses: a simple consistent set, NOT an identified model (base 2.0, links 1-5 2.35 each, link 6 1.1,
  link 7 0.25 kg; total 15.1 kg vs about 16 kg in the spec). Inertias are those of solid boxes
  (w x w x l, l along the link): links 1-5 0.12 x 0.12 x 0.20 m, link 6 0.10 x 0.10 x 0.10 m,
  link 7 0.08 x 0.08 x 0.05 m, base 0.18 x 0.18 x 0.11 m, centred on the link segment.
  Joint damping 0.3 N m s/rad and armature 0.1 kg m^2 as for the iiwa (not identified).
  Visual geoms: class "visual" (group 2, no contacts); collision capsules: class "collision" (group 3).
-->
<mujoco model="lwr4">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast"/>

  <default>
    <default class="lwr">
      <material specular="0.5" shininess="0.4"/>
      <joint axis="0 0 1" damping="0.3" armature="0.1"/>
      <site size="0.005" group="4" rgba="0.9 0.1 0.1 1"/>
      <default class="roll_joint">
        <joint axis="0 0 1" range="-2.96706 2.96706"/>
        <default class="joint1">
          <motor ctrlrange="-176 176"/>
        </default>
        <default class="joint3">
          <motor ctrlrange="-100 100"/>
        </default>
        <default class="joint5">
          <motor ctrlrange="-100 100"/>
        </default>
        <default class="joint7">
          <motor ctrlrange="-38 38"/>
        </default>
      </default>
      <default class="pitch_joint">
        <joint range="-2.0944 2.0944"/>
        <default class="joint2">
          <joint axis="0 -1 0"/>
          <motor ctrlrange="-176 176"/>
        </default>
        <default class="joint4">
          <joint axis="0 1 0"/>
          <motor ctrlrange="-100 100"/>
        </default>
        <default class="joint6">
          <joint axis="0 -1 0"/>
          <motor ctrlrange="-38 38"/>
        </default>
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
    <material class="lwr" name="lwr_orange" rgba="1.0 0.5 0.08 1"/>
    <material class="lwr" name="lwr_white" rgba="0.93 0.92 0.88 1"/>
    <material class="lwr" name="lwr_grey" rgba="0.55 0.56 0.58 1"/>
    <material class="lwr" name="lwr_dark" rgba="0.15 0.15 0.16 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="lwr">
      <inertial pos="0 0 0.055" mass="2" diaginertia="0.00742 0.00742 0.0108"/>
      <geom class="visual" type="cylinder" fromto="0 0 0 0 0 0.02" size="0.095" material="lwr_dark"/>
      <geom class="visual" type="cylinder" fromto="0 0 0.02 0 0 0.11" size="0.075" material="lwr_orange"/>
      <geom class="collision" type="cylinder" fromto="0 0 0 0 0 0.11" size="0.09"/>
      <body name="link1" pos="0 0 0.11">
        <inertial pos="0 0 0.1" mass="2.35" diaginertia="0.01065 0.01065 0.00564"/>
        <joint name="joint1" class="joint1"/>
        <geom class="visual" type="cylinder" fromto="0 0 -0.004 0 0 0.02" size="0.077" material="lwr_white"/>
        <geom class="visual" type="capsule" fromto="0 0 0.03 0 0 0.2005" size="0.065" material="lwr_orange"/>
        <geom class="collision" type="capsule" fromto="0 0 0.03 0 0 0.2005" size="0.065"/>
        <body name="link2" pos="0 0 0.2005">
          <inertial pos="0 0 0.1" mass="2.35" diaginertia="0.01065 0.01065 0.00564"/>
          <joint name="joint2" class="joint2"/>
          <geom class="visual" type="cylinder" fromto="0 -0.07 0 0 0.07 0" size="0.068" material="lwr_white"/>
          <geom class="visual" type="cylinder" fromto="0 -0.074 0 0 0.074 0" size="0.03" material="lwr_grey"/>
          <geom class="visual" type="capsule" fromto="0 0 0.03 0 0 0.185" size="0.062" material="lwr_orange"/>
          <geom class="collision" type="capsule" fromto="0 0 0 0 0 0.185" size="0.065"/>
          <body name="link3" pos="0 0 0.2">
            <inertial pos="0 0 0.1" mass="2.35" diaginertia="0.01065 0.01065 0.00564"/>
            <joint name="joint3" class="joint3"/>
            <geom class="visual" type="cylinder" fromto="0 0 -0.012 0 0 0.012" size="0.066" material="lwr_white"/>
            <geom class="visual" type="capsule" fromto="0 0 0.02 0 0 0.2" size="0.06" material="lwr_orange"/>
            <geom class="collision" type="capsule" fromto="0 0 0.02 0 0 0.2" size="0.06"/>
            <body name="link4" pos="0 0 0.2">
              <inertial pos="0 0 0.1" mass="2.35" diaginertia="0.01065 0.01065 0.00564"/>
              <joint name="joint4" class="joint4"/>
              <geom class="visual" type="cylinder" fromto="0 -0.066 0 0 0.066 0" size="0.064" material="lwr_white"/>
              <geom class="visual" type="cylinder" fromto="0 -0.07 0 0 0.07 0" size="0.028" material="lwr_grey"/>
              <geom class="visual" type="capsule" fromto="0 0 0.03 0 0 0.18" size="0.058" material="lwr_orange"/>
              <geom class="collision" type="capsule" fromto="0 0 0 0 0 0.18" size="0.06"/>
              <body name="link5" pos="0 0 0.195">
                <inertial pos="0 0 0.1" mass="2.35" diaginertia="0.01065 0.01065 0.00564"/>
                <joint name="joint5" class="joint5"/>
                <geom class="visual" type="cylinder" fromto="0 0 -0.012 0 0 0.012" size="0.06" material="lwr_white"/>
                <geom class="visual" type="capsule" fromto="0 0 0.02 0 0 0.195" size="0.052" material="lwr_orange"/>
                <geom class="collision" type="capsule" fromto="0 0 0.02 0 0 0.195" size="0.054"/>
                <body name="link6" pos="0 0 0.195">
                  <inertial pos="0 0 0" mass="1.1" diaginertia="0.00183 0.00183 0.00183"/>
                  <joint name="joint6" class="joint6"/>
                  <geom class="visual" type="cylinder" fromto="0 -0.058 0 0 0.058 0" size="0.056" material="lwr_white"/>
                  <geom class="visual" type="cylinder" fromto="0 -0.062 0 0 0.062 0" size="0.024" material="lwr_grey"/>
                  <geom class="collision" type="capsule" fromto="0 -0.04 0 0 0.04 0" size="0.056"/>
                  <body name="link7" pos="0 0 0.03">
                    <inertial pos="0 0 0.025" mass="0.25" diaginertia="0.000185 0.000185 0.000267"/>
                    <joint name="joint7" class="joint7"/>
                    <geom class="visual" type="cylinder" fromto="0 0 0.02 0 0 0.04" size="0.045" material="lwr_orange"/>
                    <geom class="visual" type="cylinder" fromto="0 0 0.04 0 0 0.048" size="0.04" material="lwr_grey"/>
                    <geom class="collision" type="cylinder" fromto="0 0 0.02 0 0 0.048" size="0.045"/>
                    <site name="attachment_site" pos="0 0 0.048"/>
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
    <key name="home" qpos="0 -0.4372 0 1.353 0 -1.3514 0" ctrl="0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
