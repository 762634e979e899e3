<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE bodies_system SYSTEM "../../../templates/bodies.dtd">
<!-- taut-multibody test model: chain of universal and spherical joints -->
<bodies_system>
    <links display_range="-2 2 -2 2 -2 2" view_angle="-37 32">
      <link_rigid num="1" name="u_xy">
        <joint type="U_XY" q_initial="0.0 0.0" q_min="-0.9 -0.9" q_max="0.9 0.9"/>
        <physical>
          <mass>0.8</mass>
          <com_location>0.0 0.0 0.15</com_location>
          <inertia ref="com">
            <Ixx>0.006</Ixx>
            <Iyy>0.006</Iyy>
            <Izz>0.002</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>0</num>
          <location>0.0 0.0 0.0</location>
        </parent>
      </link_rigid>
      <link_rigid num="2" name="s_euler">
        <joint type="S_EULER_XYZ" q_initial="0.0 0.0 0.0" q_min="-1.0 -1.0 -1.0" q_max="1.0 1.0 1.0"/>
        <physical>
          <mass>0.7</mass>
          <com_location>0.01 0.0 0.14</com_location>
          <inertia ref="com">
            <Ixx>0.005</Ixx>
            <Iyy>0.006</Iyy>
            <Izz>0.002</Izz>
            <Ixy>0.0005</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>1</num>
          <location>0.0 0.0 0.3</location>
        </parent>
      </link_rigid>
      <link_rigid num="3" name="u_yz">
        <joint type="U_YZ" q_initial="0.0 0.0" q_min="-0.9 -0.9" q_max="0.9 0.9"/>
        <physical>
          <mass>0.6</mass>
          <com_location>0.0 0.01 0.12</com_location>
          <inertia ref="com">
            <Ixx>0.004</Ixx>
            <Iyy>0.004</Iyy>
            <Izz>0.0015</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>2</num>
          <location>0.0 0.0 0.3</location>
        </parent>
      </link_rigid>
      <link_rigid num="4" name="u_xz">
        <joint type="U_XZ" q_initial="0.0 0.0" q_min="-0.9 -0.9" q_max="0.9 0.9"/>
        <physical>
          <mass>0.5</mass>
          <com_location>0.0 0.0 0.1</com_location>
          <inertia ref="joint">
            <Ixx>0.0085</Ixx>
            <Iyy>0.009</Iyy>
            <Izz>0.001</Izz>
            <Ixy>0</Ixy>
            <Ixz>0.0002</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>3</num>
          <location>0.0 0.0 0.25</location>
        </parent>
      </link_rigid>
      <link_rigid num="5" name="s_fixed">
        <joint type="S_FIXED_XYZ" q_initial="0.0 0.0 0.0" q_min="-1.0 -1.0 -1.0" q_max="1.0 1.0 1.0"/>
        <physical>
          <mass>0.4</mass>
          <com_location>0.02 0.0 0.08</com_location>
          <inertia ref="com">
            <Ixx>0.002</Ixx>
            <Iyy>0.002</Iyy>
            <Izz>0.001</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0.0001</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>4</num>
          <location>0.0 0.0 0.2</location>
        </parent>
      </link_rigid>
    </links>
</bodies_system>
