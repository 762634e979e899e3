<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE bodies_system SYSTEM "../../../templates/bodies.dtd">
<!-- taut-multibody test model: point mass moving in xz (P_XZ) inside a 2 x 1.8 frame -->
<bodies_system>
    <links display_range="-2 2 -2 2 -2 2" view_angle="-37 32">
      <link_rigid num="1" name="mass">
        <joint type="P_XZ" q_initial="1.0 0.9" q_min="0.2 0.2" q_max="1.8 1.6"/>
        <physical>
          <mass>5</mass>
          <com_location>0.0 0.0 0.0</com_location>
          <inertia ref="com">
            <Ixx>0</Ixx>
            <Iyy>0</Iyy>
            <Izz>0</Izz>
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
    </links>
</bodies_system>
