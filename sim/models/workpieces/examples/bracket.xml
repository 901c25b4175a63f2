<!-- Example workpiece as MJCF: a bracket made of a plate and a boss.  The plant uses the
     upright box, cylinder, sphere and ellipsoid geoms, projected on the plane (a union);
     the plane is ignored.  Positions are in the piece frame; the .wp file gives the pose. -->
<mujoco model="bracket">
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <geom name="plate" type="box" size="0.05 0.02 0.01" pos="0 0 0"/>
    <geom name="boss" type="cylinder" size="0.025 0.01" pos="0.05 0 0"/>
    <geom name="lug" type="box" size="0.01 0.03 0.01" pos="-0.04 0.02 0" euler="0 0 20"/>
  </worldbody>
</mujoco>
