<?xml version="1.0" encoding="utf-8"?>
<!-- taut study model (CASPR schema, taut's own numbers): a 4-DoF tendon-driven arm, spherical shoulder and elbow, 9 cables -->
<bodies_system>
    <links display_range="-2 2 -2 2 0 3" view_angle="-37 32">
      <link_rigid num="1" name="upper arm">
        <joint type="S_EULER_XYZ" q_initial="0.3 0.2 0" q_min="-1.0 -1.0 -0.8" q_max="1.0 1.0 0.8"/>
        <physical>
          <mass>2.0</mass>
          <com_location>0 0 -0.15</com_location>
          <end_location>0 0 -0.3</end_location>
          <inertia ref="com">
            <Ixx>0.015</Ixx>
            <Iyy>0.015</Iyy>
            <Izz>0.002</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>0</num>
          <location>0 0 1.4</location>
        </parent>
      </link_rigid>
      <link_rigid num="2" name="forearm">
        <joint type="R_Y" q_initial="0.8" q_min="0.0" q_max="2.0"/>
        <physical>
          <mass>1.2</mass>
          <com_location>0 0 -0.12</com_location>
          <end_location>0 0 -0.25</end_location>
          <inertia ref="com">
            <Ixx>0.006</Ixx>
            <Iyy>0.006</Iyy>
            <Izz>0.001</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>1</num>
          <location>0 0 -0.3</location>
        </parent>
      </link_rigid>
    </links>
</bodies_system>
