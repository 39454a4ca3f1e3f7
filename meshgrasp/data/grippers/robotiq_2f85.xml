<mujoco model="meshgrasp-hand-robotiq-2f85">
  <worldbody>
    <body name="hand">
      <inertial pos="0 0 0" mass="0.7" diaginertia="0.003 0.003 0.003" />
      <geom name="palm" type="box" size="0.0425 0.0375 0.031" pos="0 0 0.031" />
      <geom name="coupler_left" type="box" size="0.005 0.011 0.029" pos="-0.065 0 0.0747" quat="0.998187693 0 -0.0601774795 0" />
      <geom name="coupler_right" type="box" size="0.005 0.011 0.029" pos="0.065 0 0.0747" quat="0.998187693 0 0.0601774795 0" />
      <geom name="spring_link_left" type="box" size="0.005 0.011 0.03375" pos="-0.0316 0 0.083" quat="0.940584806 0 -0.339558865 0" />
      <geom name="spring_link_right" type="box" size="0.005 0.011 0.03375" pos="0.0316 0 0.083" quat="0.940584806 0 0.339558865 0" />
      <geom name="driver_left" type="box" size="0.005 0.011 0.0209" pos="-0.0464 0 0.0529" quat="-0.661311865 0 0.75011107 0" />
      <geom name="driver_right" type="box" size="0.005 0.011 0.0209" pos="0.0464 0 0.0529" quat="0.661311865 0 0.75011107 0" />
      <body name="finger_left" pos="-0.0465 0 0.13095">
        <joint name="slide_left" type="slide" axis="1 0 0" />
        <inertial pos="0 0 0" mass="0.02" diaginertia="1e-5 1e-5 1e-5" />
        <geom name="finger_left" type="box" size="0.004 0.011 0.01875" />
        <geom name="follower_left" type="box" size="0.01125 0.011 0.02735" pos="-0.01525 0 -0.0086" />
      </body>
      <body name="finger_right" pos="0.0465 0 0.13095">
        <joint name="slide_right" type="slide" axis="-1 0 0" />
        <inertial pos="0 0 0" mass="0.02" diaginertia="1e-5 1e-5 1e-5" />
        <geom name="finger_right" type="box" size="0.004 0.011 0.01875" />
        <geom name="follower_right" type="box" size="0.01125 0.011 0.02735" pos="0.01525 0 -0.0086" />
      </body>
    </body>
  </worldbody>
</mujoco>
