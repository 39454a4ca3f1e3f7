<mujoco model="meshgrasp-hand-panda">
  <worldbody>
    <body name="hand">
      <inertial pos="0 0 0" mass="0.7" diaginertia="0.003 0.003 0.003" />
      <geom name="palm" type="box" size="0.10225 0.03165 0.04595" pos="0 0 0.02005" />
      <body name="finger_left" pos="-0.05325 0 0.0891">
        <joint name="slide_left" type="slide" axis="1 0 0" />
        <inertial pos="0 0 0" mass="0.02" diaginertia="1e-5 1e-5 1e-5" />
        <geom name="finger_left" type="box" size="0.01325 0.0105 0.0231" />
      </body>
      <body name="finger_right" pos="0.05325 0 0.0891">
        <joint name="slide_right" type="slide" axis="-1 0 0" />
        <inertial pos="0 0 0" mass="0.02" diaginertia="1e-5 1e-5 1e-5" />
        <geom name="finger_right" type="box" size="0.01325 0.0105 0.0231" />
      </body>
    </body>
  </worldbody>
</mujoco>
