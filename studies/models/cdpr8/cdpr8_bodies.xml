<?xml version="1.0" encoding="utf-8"?>
<!-- taut study model (CASPR schema, taut's own numbers): a 6-DoF cable-driven parallel robot, 8 cables, 4 x 3 x 2.5 m frame -->
<bodies_system>
    <links display_range="-2 2 -2 2 0 3" view_angle="-37 32">
      <link_rigid num="1" name="platform">
        <joint type="SPATIAL_EULER_XYZ" q_initial="0 0 1.25 0 0 0" q_min="-1.9 -1.4 0.1 -0.5 -0.5 -0.5" q_max="1.9 1.4 2.4 0.5 0.5 0.5"/>
        <physical>
          <mass>10.0</mass>
          <com_location>0 0 0</com_location>
          <inertia ref="com">
            <Ixx>0.12</Ixx>
            <Iyy>0.12</Iyy>
            <Izz>0.18</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>0</num>
          <location>0 0 0</location>
        </parent>
      </link_rigid>
    </links>
</bodies_system>
