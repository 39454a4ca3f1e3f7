<mujoco model="meshgrasp-hand-robotiq-2f140">
  <worldbody>
    <body name="hand">
      <inertial pos="0 0 0" mass="0.7" diaginertia="0.003 0.003 0.003" />
      <geom name="palm" type="box" size="0.0424 0.0375 0.04635" pos="0 0 0.04365" />
      <geom name="outer_knuckle_left" type="box" size="0.00825 0.0135 0.0492" pos="-0.0766 0 0.0921" quat="0.98078528 0 -0.195090322 0" />
      <geom name="outer_knuckle_right" type="box" size="0.00825 0.0135 0.0492" pos="0.0766 0 0.0921" quat="0.98078528 0 0.195090322 0" />
      <geom name="inner_knuckle_left" type="box" size="0.006 0.0195 0.056" pos="-0.045 0 0.0996" quat="0.938793995 0 -0.344479078 0" />
      <geom name="inner_knuckle_right" type="box" size="0.006 0.0195 0.056" pos="0.045 0 0.0996" quat="0.938793995 0 0.344479078 0" />
      <geom name="driver_left" type="box" size="0.0326 0.012 0.01115" pos="-0.0364 0 0.0583" quat="0.999420902 0 -0.0340273505 0" />
      <geom name="driver_right" type="box" size="0.0326 0.012 0.01115" pos="0.0364 0 0.0583" quat="0.999420902 0 0.0340273505 0" />
      <body name="finger_left" pos="-0.06805 0 0.177">
        <joint name="slide_left" type="slide" axis="1 0 0" />
        <inertial pos="0 0 0" mass="0.02" diaginertia="1e-5 1e-5 1e-5" />
        <geom name="finger_left" type="box" size="0.00375 0.015 0.035" />
        <geom name="outer_finger_left" type="box" size="0.01275 0.0075 0.0282" pos="-0.01175 0 -0.0284" quat="0.976859298 0 0.213882938 0" />
      </body>
      <body name="finger_right" pos="0.06805 0 0.177">
        <joint name="slide_right" type="slide" axis="-1 0 0" />
        <inertial pos="0 0 0" mass="0.02" diaginertia="1e-5 1e-5 1e-5" />
        <geom name="finger_right" type="box" size="0.00375 0.015 0.035" />
        <geom name="outer_finger_right" type="box" size="0.01275 0.0075 0.0282" pos="0.01175 0 -0.0284" quat="0.976859298 0 -0.213882938 0" />
      </body>
    </body>
  </worldbody>
</mujoco>
