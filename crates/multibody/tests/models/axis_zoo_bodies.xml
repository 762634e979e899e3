<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE bodies_system SYSTEM "../../../templates/bodies.dtd">
<!-- taut-multibody test model: T_XYZ gantry, R_AXIS and P_AXIS, then R_X and R_Z -->
<bodies_system>
    <links display_range="-2 2 -2 2 -2 2" view_angle="-37 32">
      <link_rigid num="1" name="gantry">
        <joint type="T_XYZ" q_initial="0.0 0.0 0.0" q_min="-0.3 -0.3 -0.2" q_max="0.3 0.3 0.2"/>
        <physical>
          <mass>2.0</mass>
          <com_location>0.0 0.0 -0.05</com_location>
          <inertia ref="com">
            <Ixx>0.02</Ixx>
            <Iyy>0.02</Iyy>
            <Izz>0.03</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>0</num>
          <location>0.0 0.0 1.0</location>
        </parent>
      </link_rigid>
      <link_rigid num="2" name="tilted revolute">
        <joint type="R_AXIS" axis="0.3 -0.4 0.866" q_initial="0.0" q_min="-1.0" q_max="1.0"/>
        <physical>
          <mass>0.8</mass>
          <com_location>0.05 0.02 -0.1</com_location>
          <inertia ref="com">
            <Ixx>0.005</Ixx>
            <Iyy>0.006</Iyy>
            <Izz>0.004</Izz>
            <Ixy>0.0003</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>1</num>
          <location>0.0 0.0 -0.1</location>
        </parent>
      </link_rigid>
      <link_rigid num="3" name="tilted slider">
        <joint type="P_AXIS" axis="1.0 1.0 -2.0" q_initial="0.05" q_min="-0.1" q_max="0.2"/>
        <physical>
          <mass>0.5</mass>
          <com_location>0.0 0.02 -0.05</com_location>
          <inertia ref="com">
            <Ixx>0.002</Ixx>
            <Iyy>0.002</Iyy>
            <Izz>0.001</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>2</num>
          <location>0.05 0.0 -0.2</location>
        </parent>
      </link_rigid>
      <link_rigid num="4" name="wrist x">
        <joint type="R_X" q_initial="0.0" q_min="-1.2" q_max="1.2"/>
        <physical>
          <mass>0.3</mass>
          <com_location>0.0 0.03 -0.06</com_location>
          <inertia ref="com">
            <Ixx>0.001</Ixx>
            <Iyy>0.0012</Iyy>
            <Izz>0.0008</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>3</num>
          <location>0.0 0.0 -0.1</location>
        </parent>
      </link_rigid>
      <link_rigid num="5" name="wrist z">
        <joint type="R_Z" q_initial="0.0" q_min="-2.0" q_max="2.0"/>
        <physical>
          <mass>0.2</mass>
          <com_location>0.04 0.0 -0.03</com_location>
          <inertia ref="joint">
            <Ixx>0.0006</Ixx>
            <Iyy>0.0007</Iyy>
            <Izz>0.0005</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>4</num>
          <location>0.0 0.0 -0.1</location>
        </parent>
      </link_rigid>
    </links>
</bodies_system>
