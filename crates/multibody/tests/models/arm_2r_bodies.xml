<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE bodies_system SYSTEM "../../../templates/bodies.dtd">
<!-- taut-multibody test model: planar 2R arm in xz (R_Y, R_Y), inertia about the joint -->
<bodies_system>
    <links display_range="-2 2 -2 2 -2 2" view_angle="-37 32">
      <link_rigid num="1" name="upper arm">
        <joint type="R_Y" q_initial="0.3" q_min="-1.2" q_max="1.2"/>
        <physical>
          <mass>2.0</mass>
          <com_location>0.25 0.0 0.0</com_location>
          <end_location>0.5 0.0 0.0</end_location>
          <inertia ref="joint">
            <Ixx>0.01</Ixx>
            <Iyy>0.17</Iyy>
            <Izz>0.17</Izz>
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
      <link_rigid num="2" name="forearm">
        <joint type="R_Y" q_initial="-0.4" q_min="-1.5" q_max="1.5"/>
        <physical>
          <mass>1.2</mass>
          <com_location>0.2 0.0 0.0</com_location>
          <end_location>0.4 0.0 0.0</end_location>
          <inertia ref="joint">
            <Ixx>0.004</Ixx>
            <Iyy>0.07</Iyy>
            <Izz>0.07</Izz>
            <Ixy>0</Ixy>
            <Ixz>0</Ixz>
            <Iyz>0</Iyz>
          </inertia>
        </physical>
        <parent>
          <num>1</num>
          <location>0.5 0.0 0.0</location>
        </parent>
      </link_rigid>
    </links>
</bodies_system>
