<?xml version="1.0" encoding="utf-8"?>
<!-- taut study model (CASPR schema, taut's own numbers): a point mass moving in the xz plane, 4 cables -->
<bodies_system>
    <links display_range="-2 2 -2 2 0 3" view_angle="-37 32">
      <link_rigid num="1" name="mass">
        <joint type="P_XZ" q_initial="1.0 1.0" q_min="0.05 0.05" q_max="1.95 1.95"/>
        <physical>
          <mass>1.5</mass>
          <com_location>0 0 0</com_location>
          <inertia ref="com">
            <Ixx>0.001</Ixx>
            <Iyy>0.001</Iyy>
            <Izz>0.001</Izz>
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
