<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE bodies_system SYSTEM "../../../templates/bodies.dtd">
<!-- taut-multibody test model: tree: two planar carriages on the base, sliders and a turret -->
<bodies_system>
    <links display_range="-2 2 -2 2 -2 2" view_angle="-37 32">
      <link_rigid num="1" name="xz carriage">
        <joint type="PLANAR_XZ" q_initial="0.0 0.0 0.0" q_min="-0.3 -0.3 -0.7" q_max="0.3 0.3 0.7"/>
        <physical>
          <mass>1.5</mass>
          <com_location>0.05 0.0 0.02</com_location>
          <inertia ref="com">
            <Ixx>0.01</Ixx>
            <Iyy>0.02</Iyy>
            <Izz>0.015</Izz>
            <Ixy>0</Ixy>
            <Ixz>0.001</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>0</num>
          <location>1.0 0.0 0.0</location>
        </parent>
      </link_rigid>
      <link_rigid num="2" name="yz carriage">
        <joint type="PLANAR_YZ" q_initial="0.0 0.0 0.0" q_min="-0.3 -0.3 -0.7" q_max="0.3 0.3 0.7"/>
        <physical>
          <mass>1.4</mass>
          <com_location>0.0 0.04 0.03</com_location>
          <inertia ref="com">
            <Ixx>0.02</Ixx>
            <Iyy>0.01</Iyy>
            <Izz>0.012</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0.001</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>0</num>
          <location>-1.0 0.0 0.0</location>
        </parent>
      </link_rigid>
      <link_rigid num="3" name="x slider">
        <joint type="P_X" q_initial="0.2" q_min="0.1" q_max="0.4"/>
        <physical>
          <mass>0.5</mass>
          <com_location>0.02 0.01 0.0</com_location>
          <inertia ref="com">
            <Ixx>0.001</Ixx>
            <Iyy>0.002</Iyy>
            <Izz>0.002</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>1</num>
          <location>0.1 0.0 0.0</location>
        </parent>
      </link_rigid>
      <link_rigid num="4" name="xy slider">
        <joint type="P_XY" q_initial="0.0 0.2" q_min="-0.2 0.1" q_max="0.2 0.4"/>
        <physical>
          <mass>0.6</mass>
          <com_location>0.0 0.02 0.01</com_location>
          <inertia ref="com">
            <Ixx>0.002</Ixx>
            <Iyy>0.001</Iyy>
            <Izz>0.002</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>2</num>
          <location>0.0 0.1 0.0</location>
        </parent>
      </link_rigid>
      <link_rigid num="5" name="xy turret">
        <joint type="PLANAR_XY" q_initial="0.0 0.0 0.0" q_min="-0.2 -0.2 -1.0" q_max="0.2 0.2 1.0"/>
        <physical>
          <mass>0.4</mass>
          <com_location>0.03 0.0 0.02</com_location>
          <inertia ref="joint">
            <Ixx>0.001</Ixx>
            <Iyy>0.001</Iyy>
            <Izz>0.0015</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>4</num>
          <location>0.0 0.2 0.05</location>
        </parent>
      </link_rigid>
    </links>
</bodies_system>
