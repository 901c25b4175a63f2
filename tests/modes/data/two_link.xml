<!-- test model for tools/gen_model.py (tests/modes/test_gen_model.py): degrees, a default class,
     a link-1 frame rotated about z, a rotated inertial, a nested probe body, joint armature and
     damping, a joint axis offset (joint pos) on link 2.  Every diaginertia is a physical one
     (A + B >= C for each ordering, which stock MuJoCo 2.2 checks; tests/live/test_mjcf.py loads it);
     only Izz counts for the planar constants (a: 0.05; b: its iyy 0.03, rotated onto z). -->
<mujoco model="two_link_test">
  <compiler angle="degree"/>
  <default>
    <joint type="hinge" axis="0 0 1" armature="0.01" damping="0.5"/>
    <default class="elbow">
      <joint armature="0.02"/>
    </default>
  </default>
  <worldbody>
    <body name="a" pos="0.1 0.2 0" euler="0 0 40">
      <joint name="ja"/>
      <inertial pos="0.2 0.01 0" mass="4" diaginertia="0.03 0.04 0.05"/>
      <body name="b" pos="0.45 0 0.1" euler="0 0 -15">
        <joint name="jb" class="elbow" damping="0.7" pos="0.05 0 0"/>
        <inertial pos="0.2 0.02 0" quat="0.7071067811865476 0.7071067811865476 0 0" mass="2" diaginertia="0.02 0.03 0.015"/>
        <body name="tool" pos="0.35 0 0">
          <inertial pos="0.01 0 -0.05" mass="0.5" diaginertia="0.001 0.001 0.002"/>
          <site name="tip" pos="0.05 0 -0.1"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
