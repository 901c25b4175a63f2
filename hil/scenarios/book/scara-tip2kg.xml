<!-- Book HIL model-mismatch variant: sim/models/scara.xml with a 2 kg payload at the probe (mass 0.45 -> 2.45 kg at the same point); everything else identical (tests/book/book_hil.py checks it). The firmware keeps the model of sim/models/scara.xml.

  scara-fc: the planar SCARA of the seed paper (Ziliani, Visioli, Legnani), MuJoCo 2.2 MJCF.

  Two links of 0.33 m (paper §II), joints about +z (horizontal plane: gravity gives no joint torque).
  The z axis is blocked in the paper's experiments and is not modelled.  The probe (ATI Gamma-class
  F/T sensor + probe shaft + 8 mm ball bearing) is held at constant orientation by a belt; its
  rotational inertia is negligible (≈2e-4 kg·m²), so it is lumped as a body fixed on link 2.

  Masses and inertias: the paper gives none.  The values are an industrial SCARA of 0.66 m reach
  (Adept Cobra s600 / Epson G6-65 class, robot mass 27–41 kg, most of it in the base):
    link1: cast arm + elbow motor and Harmonic Drive  6.0 kg, COM 0.18 m, Izz(COM) 0.070 kg·m²
    link2: forearm casting, belt, pulleys             3.0 kg, COM 0.14 m, Izz(COM) 0.035 kg·m²
    probe: F/T sensor 0.26 kg + adapter + probe       0.45 kg at the tip,  Izz(COM) 2e-4 kg·m²
  [E] estimates, see docs/plant.md.  Rotor and wave-generator inertias are in the drive
  parameters (j*.rotor_inertia), not here: the joints have armature 0.

  Machine-readable for the gain-schedule tool: the <inertial> elements of bodies link1, link2,
  probe (pos = COM in the body frame, mass, diaginertia about the COM; izz is the third value),
  body link2 pos x = l1, body probe pos x + site tip pos x = l2, joint ranges in radians.

  MuJoCo 2.2.2 rules: autolimits is off, so every limited joint says limited="true".
  Contact is not computed by MuJoCo: the probe-workpiece contact is an explicit penalty force
  (sim/plant.cc), so no geom collides (contype = conaffinity = 0).
-->
<mujoco model="scara">
  <compiler angle="radian" autolimits="false"/>
  <option timestep="0.0001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>
    <joint type="hinge" axis="0 0 1" limited="true" damping="0" armature="0" frictionloss="0"/>
  </default>
  <worldbody>
    <geom name="base" type="cylinder" size="0.1 0.2" pos="0 0 -0.2" rgba="0.3 0.3 0.35 1"/>
    <body name="link1" pos="0 0 0.05">
      <joint name="j1" range="-2.6529 2.6529"/>
      <inertial pos="0.18 0 0" mass="6.0" diaginertia="0.012 0.070 0.070"/>
      <geom type="capsule" fromto="0 0 0 0.33 0 0" size="0.05"/>
      <body name="link2" pos="0.33 0 0.06">
        <joint name="j2" range="-2.5744 2.5744"/>
        <inertial pos="0.14 0 0" mass="3.0" diaginertia="0.006 0.035 0.035"/>
        <geom type="capsule" fromto="0 0 0 0.33 0 0" size="0.035"/>
        <body name="probe" pos="0.33 0 0">
          <inertial pos="0 0 -0.08" mass="2.45" diaginertia="0.0010 0.0010 0.0002"/>
          <site name="sensor" pos="0 0 -0.03" size="0.03"/>
          <geom type="cylinder" fromto="0 0 -0.03 0 0 -0.16" size="0.01"/>
          <site name="tip" pos="0 0 -0.17" size="0.004"/>
          <geom type="sphere" pos="0 0 -0.17" size="0.004" rgba="0.9 0.9 0.2 1"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
