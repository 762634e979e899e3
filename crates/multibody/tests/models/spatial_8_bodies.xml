<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE bodies_system SYSTEM "../../../templates/bodies.dtd">
<!-- taut-multibody test model: spatial 6-DoF platform (SPATIAL_EULER_XYZ), 8 cables -->
<bodies_system>
    <links display_range="-2 2 -2 2 -2 2" view_angle="-37 32">
      <link_rigid num="1" name="platform">
        <joint type="SPATIAL_EULER_XYZ" q_initial="0.0 0.0 0.1 0.0 0.0 0.0" q_min="-0.8 -0.6 -0.5 -0.6 -0.6 -0.8" q_max="0.8 0.6 0.7 0.6 0.6 0.8"/>
        <physical>
          <mass>3.0</mass>
          <com_location>0.01 -0.02 0.05</com_location>
          <inertia ref="com">
            <Ixx>0.08</Ixx>
            <Iyy>0.07</Iyy>
            <Izz>0.1</Izz>
            <Ixy>0.004</Ixy>
            <Ixz>-0.003</Ixz>
            <Iyz>0.002</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>0</num>
          <location>0.0 0.0 1.0</location>
        </parent>
      </link_rigid>
    </links>
</bodies_system>
