<?xml version="1.0"?>
<!--
  The wave energy converter of Dang Tri Dung's thesis (shared/thesis/MODEL.md §1) as a
  kinematic tree. Frames: x along the waves, y horizontal normal to them, z up. The
  world origin is on the buoy axis at the still-water level. The tilt axis passes
  through the buoy's sphere centre at rest (a - d above the water), so tilting the frame
  leaves the buoy's equilibrium where it is (as the lumped model assumes: heave
  z = l cos(beta), surge x = l sin(beta)); frame-fixed parts are placed from that pivot.

  Kinematics of the rectifier (BRMC): the rack, on the buoy's shaft, drives pinion_up
  (on +x) and pinion_down (on -x); each pinion's input shaft carries a one-way bearing to
  its drive gear; both drive gears (radius 0.08 m) mesh with the one driven gear (radius
  0.02 m, k_g = 4) on the output shaft, which also carries the flywheel and the brake
  rotor. Up-stroke: pinion_up turns +y and drives; down-stroke: pinion_down turns +y and
  drives; the output shaft always turns about its axis (0 -1 0). The pitch radii are the
  radii of the collision cylinders named pitch_circle of the pinions, drive gears and output
  shaft; the rack's pitch lines are the x faces of the buoy's collision box
  rack_pitch_lines (twin::mechanism::Mechanism reads them from there).

  Masses are the study's where it gives them: the buoy's (78 kg) is replaced by the
  scenario's buoy.mass_kg, the flywheel's inertia about its axis (0.0175 kg m2) by
  pto.flywheel_inertia_kg_m2 (less the other output-side inertias). The tilt joint's
  origin height (the buoy's sphere centre, a - d above the water at rest) is set from the
  scenario's draft; the value here is for 78 kg (draft 0.2169 m). Visual meshes are in
  assets/meshes/.
-->
<robot name="wec">
  <link name="world"/>

  <link name="tilt_frame">
    <inertial>
      <origin xyz="0 0 0.6" rpy="0 0 0"/>
      <mass value="120.0"/>
      <inertia ixx="40.0" ixy="0" ixz="0" iyy="40.0" iyz="0" izz="10.0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/tilt_frame.obj"/></geometry>
      <material name="frame"><color rgba="0.45 0.47 0.50 1"/></material>
    </visual>
    <!-- The shaft's guide: two linear bushings on the frame, centred on the shaft axis
         (their z is the bushing's position along the shaft above the pivot). The lower
         one is the pair of guide rollers on the frame's plate, the upper one the square
         bushing under the top beams. They carry every load across the shaft; its
         friction is pto.losses.guide_friction_coefficient times |N_lower| + |N_upper|. -->
    <collision name="guide_bushing_lower">
      <origin xyz="0 0 0.7219" rpy="0 0 0"/>
      <geometry><box size="0.09 0.06 0.05"/></geometry>
    </collision>
    <collision name="guide_bushing_upper">
      <origin xyz="0 0 1.4669" rpy="0 0 0"/>
      <geometry><box size="0.09 0.09 0.14"/></geometry>
    </collision>
  </link>

  <link name="buoy">
    <!-- Hemisphere (solid approximation, centre of mass 3a/8 below the flat face),
         thrust shaft and rack as one rigid link; origin at the sphere centre. -->
    <inertial>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <mass value="78.0"/>
      <inertia ixx="7.28" ixy="0" ixz="0" iyy="7.28" iyz="0" izz="11.23"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/buoy.obj"/></geometry>
      <material name="buoy"><color rgba="0.95 0.55 0.10 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/rack.obj"/></geometry>
      <material name="steel"><color rgba="0.70 0.72 0.75 1"/></material>
    </visual>
    <!-- The rack's teeth between its pitch lines: x from -0.008 to 0.008 m (the pitch
         lines, where the pinions roll), z from 0.4 to 1.3 m along the shaft. -->
    <collision name="rack_pitch_lines">
      <origin xyz="0 0 0.85" rpy="0 0 0"/>
      <geometry><box size="0.016 0.024 0.9"/></geometry>
    </collision>
  </link>

  <link name="pinion_up">
    <inertial>
      <origin xyz="0 0.03 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.00075" iyz="0" izz="0.0006"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/pinion.obj"/></geometry>
      <material name="pinion"><color rgba="0.25 0.45 0.85 1"/></material>
    </visual>
    <!-- Pitch cylinder: pitch radius 0.05 m (20 teeth of module 5 mm), face width. -->
    <collision name="pitch_circle">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.024"/></geometry>
    </collision>
  </link>

  <link name="pinion_down">
    <inertial>
      <origin xyz="0 0.03 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.00075" iyz="0" izz="0.0006"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/pinion.obj"/></geometry>
      <material name="pinion"><color rgba="0.25 0.45 0.85 1"/></material>
    </visual>
    <!-- Pitch cylinder: pitch radius 0.05 m (20 teeth of module 5 mm), face width. -->
    <collision name="pitch_circle">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.024"/></geometry>
    </collision>
  </link>

  <link name="drive_gear_up">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0013" ixy="0" ixz="0" iyy="0.00256" iyz="0" izz="0.0013"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/drive_gear.obj"/></geometry>
      <material name="gear"><color rgba="0.55 0.55 0.60 1"/></material>
    </visual>
    <!-- Pitch cylinder: pitch radius 0.08 m (32 teeth of module 5 mm), face width. -->
    <collision name="pitch_circle">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.02"/></geometry>
    </collision>
  </link>

  <link name="drive_gear_down">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0013" ixy="0" ixz="0" iyy="0.00256" iyz="0" izz="0.0013"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/drive_gear.obj"/></geometry>
      <material name="gear"><color rgba="0.55 0.55 0.60 1"/></material>
    </visual>
    <!-- Pitch cylinder: pitch radius 0.08 m (32 teeth of module 5 mm), face width. -->
    <collision name="pitch_circle">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.02"/></geometry>
    </collision>
  </link>

  <link name="output_shaft">
    <!-- Output shaft with the driven gear (radius 0.02 m). -->
    <inertial>
      <origin xyz="0 0.12 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/output_shaft.obj"/></geometry>
      <material name="steel"><color rgba="0.70 0.72 0.75 1"/></material>
    </visual>
    <!-- Pitch cylinder of the driven gear: pitch radius 0.02 m (8 teeth of module 5 mm),
         its face from y = -0.014 to 0.044 m, across both drive gears' faces. -->
    <collision name="pitch_circle">
      <origin xyz="0 0.015 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.02" length="0.058"/></geometry>
    </collision>
  </link>

  <link name="flywheel">
    <!-- Steel disk with spokes; iyy (about the shaft) is the study's I_fl. -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.00880" ixy="0" ixz="0" iyy="0.0175" iyz="0" izz="0.00880"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/flywheel.obj"/></geometry>
      <material name="flywheel"><color rgba="0.20 0.65 0.35 1"/></material>
    </visual>
  </link>

  <link name="brake_rotor">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/brake.obj"/></geometry>
      <material name="brake"><color rgba="0.60 0.15 0.15 1"/></material>
    </visual>
  </link>

  <!-- The variable-inertia flywheel's branch (HFW, MODEL.md §6), before the rectifier:
       its own pinion on the rack (pitch radius r_h = 0.05 m, like the PTO's), always
       meshed, with its gear (radius 0.08 m) on the same shaft, which turns the chamber's
       driven gear (radius 0.02 m: k_h = 4). The chamber turns both ways with the buoy.
       Present in the model when control.inertia is enabled with branch = "rack"; the
       model rewrites the chamber's iyy to the chamber's inertia I_hfw (empty chamber
       and oil) as the controller moves its oil. The visual drum is drawn at the
       flywheel's size; the chamber's rim channel is control.inertia.chamber's. -->
  <link name="hfw_pinion">
    <inertial>
      <origin xyz="0 -0.06 0" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.0030" ixy="0" ixz="0" iyy="0.00331" iyz="0" izz="0.0030"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/pinion.obj"/></geometry>
      <material name="pinion"><color rgba="0.25 0.45 0.85 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 -0.12 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/drive_gear.obj"/></geometry>
      <material name="gear"><color rgba="0.55 0.55 0.60 1"/></material>
    </visual>
    <!-- Pitch cylinder of the pinion on the rack: r_h = 0.05 m. -->
    <collision name="pitch_circle">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.024"/></geometry>
    </collision>
    <!-- Pitch cylinder of its gear: 0.08 m, in the plane y = -0.12 m. -->
    <collision name="gear_pitch_circle">
      <origin xyz="0 -0.12 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.02"/></geometry>
    </collision>
  </link>

  <link name="hfw_chamber">
    <!-- The chamber on its shaft, with the driven gear; iyy is I_hfw (rewritten). The
         link's axes are the frame's; the joint turns it about -y. -->
    <inertial>
      <origin xyz="0 -0.25 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0090" ixy="0" ixz="0" iyy="0.0175" iyz="0" izz="0.0090"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.12 0" rpy="0 0 3.141592653589793"/>
      <geometry><mesh filename="../assets/meshes/output_shaft.obj"/></geometry>
      <material name="steel"><color rgba="0.70 0.72 0.75 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 -0.25 0" rpy="0 0 0"/>
      <geometry><mesh filename="../assets/meshes/flywheel.obj"/></geometry>
      <material name="hfw"><color rgba="0.55 0.30 0.70 1"/></material>
    </visual>
    <!-- Pitch cylinder of the chamber's driven gear: 0.02 m, in the HFW gear's plane. -->
    <collision name="pitch_circle">
      <origin xyz="0 -0.12 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.02" length="0.03"/></geometry>
    </collision>
  </link>

  <!-- Tilt about the horizontal axis normal to the waves, driven by the linear
       actuator (position-controlled); 15 degrees is the rig's mechanical limit. -->
  <joint name="tilt" type="revolute">
    <parent link="world"/>
    <child link="tilt_frame"/>
    <origin xyz="0 0 0.3831" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2618" upper="0.2618" effort="20000" velocity="0.2"/>
  </joint>

  <!-- Buoy, thrust shaft and rack slide along the frame axis. -->
  <joint name="shaft" type="prismatic">
    <parent link="tilt_frame"/>
    <child link="buoy"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.5" upper="0.5" effort="10000" velocity="3.0"/>
  </joint>

  <!-- Pinions (pitch radius 0.05 m) on either side of the rack, whose pitch lines are
       0.008 m off the axis. -->
  <joint name="pinion_up_joint" type="continuous">
    <parent link="tilt_frame"/>
    <child link="pinion_up"/>
    <origin xyz="0.058 0 0.8669" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <joint name="pinion_down_joint" type="continuous">
    <parent link="tilt_frame"/>
    <child link="pinion_down"/>
    <origin xyz="-0.058 0 0.8669" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <!-- Drive gears on the one-way bearings, coaxial with their pinions, along the input
       shafts: 0.12 m (up) and 0.15 m (down), in two planes, so the two gears (tips
       0.085 m from their axes, 0.116 m apart) pass each other; the driven gear's face
       spans both. -->
  <joint name="drive_gear_up_joint" type="continuous">
    <parent link="tilt_frame"/>
    <child link="drive_gear_up"/>
    <origin xyz="0.058 0.12 0.8669" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <joint name="drive_gear_down_joint" type="continuous">
    <parent link="tilt_frame"/>
    <child link="drive_gear_down"/>
    <origin xyz="-0.058 0.15 0.8669" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <!-- Output shaft: the driven gear meshes with both drive gears, centre distance
       0.10 m = 0.08 + 0.02, so it sits sqrt(0.10^2 - 0.058^2) = 0.0815 m above them. -->
  <joint name="output_joint" type="continuous">
    <parent link="tilt_frame"/>
    <child link="output_shaft"/>
    <origin xyz="0 0.12 0.9484" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>

  <joint name="flywheel_joint" type="fixed">
    <parent link="output_shaft"/>
    <child link="flywheel"/>
    <origin xyz="0 0.25 0" rpy="0 0 0"/>
  </joint>

  <joint name="brake_joint" type="fixed">
    <parent link="output_shaft"/>
    <child link="brake_rotor"/>
    <origin xyz="0 0.38 0" rpy="0 0 0"/>
  </joint>
  <!-- The HFW pinion on the rack's +x pitch line, 8 rack pitches (8 pi 5 mm) above
       pinion_up, so both meet the rack in the same phase (below it the HFW gear would
       cut the frame's plate); its gear turns the chamber's
       shaft, 0.10 m = 0.08 + 0.02 along +x, about -y as the output shaft turns. Both
       gears are in the plane y = -0.12 m, on the far side of the rack from the BRMC's. -->
  <joint name="hfw_pinion_joint" type="continuous">
    <parent link="tilt_frame"/>
    <child link="hfw_pinion"/>
    <origin xyz="0.058 0 0.9926" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <joint name="hfw_chamber_joint" type="continuous">
    <parent link="tilt_frame"/>
    <child link="hfw_chamber"/>
    <origin xyz="0.158 0 0.9926" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
</robot>
