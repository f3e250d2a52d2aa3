<!--
  Wiping tool: flange -> F/T sensor (site ft_site) -> tool body -> compliant sponge -> rounded pad.

  Frame: the tool body's origin is the robot flange, +z along the tool axis from the flange toward the
  pad. Flange to pad bottom (site tool_tip at zero compression, and the rigid site tcp): 0.13 m.
  - tool (0.4 kg): F/T sensor disk, holder. Sensors ft_force / ft_torque at ft_site report, in the
    ft_site frame, the wrench the flange applies to the tool subtree (tool + sponge): pressing down with
    the tool vertical, F_z = F_contact - m_subtree g (docs/simulation.md). Sensor pad_contact is
    the ground truth: the net force of all the pad's contacts (reduce netforce, world frame), as
    the pad pushes on what it touches; the cell records its negative, the force on the pad.
  - sponge (0.05 kg) on slide joint sponge_joint, axis -z: the joint coordinate is the sponge
    COMPRESSION (positive when the pad is pushed toward the flange). Stiffness = k_env (3000 N/m
    here; wiping.scene.builder sets it), damping 30 N s/m, range -5 mm .. +20 mm. springref =
    m_sponge g / k_env (0.05 * 9.81 / 3000 here) pre-loads the spring by the sponge's weight, so with
    the tool pointing down the sponge hangs at q = 0 in free air and the contact force is exactly
    k_env * q.
    A light sprung pad between the sensor and the contact lowers the force ripple while sliding and makes
    k_env an explicit parameter (the pad contact's solimp below is what stops the contact chattering;
    docs/simulation.md).
  - pad: sphere of radius 25 mm (the sponge's rounded bottom), friction mu = 0.3, priority 1 so its
    friction and solver parameters decide the pad contact. solimp 0.05 0.95 0.002 lets the contact sit
    at about 0.57 mm penetration at 6 N instead of at distance 0, which stops it popping off while
    sliding (wiping.scene.tool.ToolParams.contact_solimp is the default; the builder sets it).
  - sites: ft_site (flange), tool_tip (pad bottom, moves with the sponge), tcp (tool body, at the pad
    bottom for zero compression; a rigid frame for IK/impedance that is not affected by sponge_joint).
  Contact bits: the pad has contype 1 / conaffinity 0 (touches only geoms with conaffinity bit 1, i.e.
  the table); the holder collision capsule contype 2 / conaffinity 0 like the arm.
  Loadable alone: the tool then hangs fixed in the world pointing up (+z).
-->
<mujoco model="tool">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast"/>

  <default>
    <default class="tool">
      <material specular="0.3" shininess="0.3"/>
      <site size="0.005" group="4" rgba="0.1 0.8 0.1 1"/>
      <default class="tool_visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="tool_collision">
        <geom group="3" contype="2" conaffinity="0" density="0" rgba="0.5 0.5 0.9 0.4"/>
        <default class="tool_pad">
          <geom contype="1" conaffinity="0" condim="3" priority="1" friction="0.3 0.005 0.0001"
                solimp="0.05 0.95 0.002 0.5 2" solref="0.004 1" rgba="0.95 0.85 0.2 1"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material class="tool" name="tool_sensor" rgba="0.2 0.2 0.22 1"/>
    <material class="tool" name="tool_alu" rgba="0.75 0.76 0.78 1"/>
    <material class="tool" name="tool_sponge" rgba="0.95 0.82 0.15 1"/>
    <material class="tool" name="tool_sponge_pad" rgba="0.25 0.6 0.25 1"/>
  </asset>

  <worldbody>
    <body name="tool" childclass="tool">
      <inertial pos="0 0 0.03" mass="0.4" diaginertia="0.00025 0.00025 0.0002"/>
      <site name="ft_site"/>
      <site name="tcp" pos="0 0 0.13"/>
      <geom class="tool_visual" type="cylinder" fromto="0 0 0 0 0 0.012" size="0.04" material="tool_alu"/>
      <geom class="tool_visual" type="cylinder" fromto="0 0 0.012 0 0 0.034" size="0.037" material="tool_sensor"/>
      <geom class="tool_visual" type="cylinder" fromto="0 0 0.034 0 0 0.04" size="0.04" material="tool_alu"/>
      <geom class="tool_visual" type="cylinder" fromto="0 0 0.04 0 0 0.08" size="0.014" material="tool_alu"/>
      <geom class="tool_visual" type="cylinder" fromto="0 0 0.072 0 0 0.08" size="0.032" material="tool_alu"/>
      <geom class="tool_collision" type="capsule" fromto="0 0 0.01 0 0 0.05" size="0.04"/>
      <body name="sponge" pos="0 0 0.08">
        <inertial pos="0 0 0.02" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <joint name="sponge_joint" type="slide" axis="0 0 -1" stiffness="3000" damping="30"
               springref="0.0001635" range="-0.005 0.02" armature="0"/>
        <geom class="tool_visual" type="cylinder" fromto="0 0 0.002 0 0 0.025" size="0.03" material="tool_sponge"/>
        <geom name="pad_visual" class="tool_visual" type="sphere" pos="0 0 0.025" size="0.025" material="tool_sponge_pad"/>
        <geom name="pad" class="tool_pad" type="sphere" pos="0 0 0.025" size="0.025"/>
        <site name="tool_tip" pos="0 0 0.05"/>
      </body>
    </body>
  </worldbody>

  <sensor>
    <force name="ft_force" site="ft_site"/>
    <torque name="ft_torque" site="ft_site"/>
    <contact name="pad_contact" geom1="pad" data="force" reduce="netforce"/>
  </sensor>
</mujoco>
