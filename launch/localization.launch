<!-- Localization on a saved map (mapper/mode localization): the map of a state file
     (~save_state, or the save-state option of fuzzy_slam_offline) frozen and published on /map, the
     robot placed in it by the global search, tf map -> odom while localized.
     Scans from a topic (any driver) or from a Hokuyo the nodelet drives itself:
     roslaunch fuzzy_slam localization.launch state_file:=$HOME/building.fzs scan:=/scan
     roslaunch fuzzy_slam localization.launch state_file:=$HOME/building.fzs input_mode:=driver port:=/dev/ttyACM0 odom_frame:= motion_model:=constant_velocity -->
<launch>
  <arg name="state_file" doc="the saved state to localize in (required)"/>
  <arg name="input_mode" default="topic" doc="topic: LaserScans from `scan`; driver: the nodelet drives a Hokuyo (port or ip_address)"/>
  <arg name="scan" default="scan" doc="topic mode: topic of the LaserScans"/>
  <arg name="port" default="/dev/ttyACM0" doc="driver mode: serial device of the Hokuyo (used when ip_address is empty)"/>
  <arg name="ip_address" default="" doc="driver mode: Ethernet / TCP address of the Hokuyo; empty: serial port"/>
  <arg name="ip_port" default="10940" doc="driver mode: TCP port of the Hokuyo"/>
  <arg name="rviz" default="false" doc="open rviz with rviz/fuzzy_slam.rviz"/>
  <arg name="map_frame" default="map" doc="frame of the map and pose"/>
  <arg name="odom_frame" default="odom" doc="odometry frame; empty: no odometry (map -> base_frame is broadcast, motion_model must not be odometry)"/>
  <arg name="base_frame" default="base_link" doc="robot base frame"/>
  <arg name="laser_frame" default="laser" doc="driver mode: frame of the scans the driver publishes"/>
  <arg name="laser_pose_from_tf" default="true" doc="take the laser mount from tf (base_frame -> laser frame) instead of laser_x/y/yaw"/>
  <arg name="laser_x" default="0.0" doc="laser mount on the base (m), broadcast on /tf_static unless laser_pose_from_tf"/>
  <arg name="laser_y" default="0.0" doc="laser mount on the base (m)"/>
  <arg name="laser_yaw" default="0.0" doc="laser mount on the base (rad)"/>
  <arg name="motion_model" default="odometry" doc="odometry, cmd_vel, constant_velocity or none"/>
  <arg name="params_file" default="" doc="optional YAML file of further parameters (e.g. relocalization: {agreeing_scans: 3})"/>
  <arg name="standalone" default="false" doc="true: run fuzzy_slam_node instead of a nodelet in its own manager"/>

  <include file="$(find fuzzy_slam)/launch/fuzzy_slam.launch.xml">
    <arg name="mode" value="localization"/>
    <arg name="state_file" value="$(arg state_file)"/>
    <arg name="input_mode" value="$(arg input_mode)"/>
    <arg name="scan_topic" value="$(arg scan)"/>
    <arg name="port" value="$(arg port)"/>
    <arg name="ip_address" value="$(arg ip_address)"/>
    <arg name="ip_port" value="$(arg ip_port)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="odom_frame" value="$(arg odom_frame)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="laser_frame" value="$(arg laser_frame)"/>
    <arg name="laser_pose_from_tf" value="$(arg laser_pose_from_tf)"/>
    <arg name="laser_x" value="$(arg laser_x)"/>
    <arg name="laser_y" value="$(arg laser_y)"/>
    <arg name="laser_yaw" value="$(arg laser_yaw)"/>
    <arg name="motion_model" value="$(arg motion_model)"/>
    <arg name="params_file" value="$(arg params_file)"/>
    <arg name="standalone" value="$(arg standalone)"/>
  </include>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find fuzzy_slam)/rviz/fuzzy_slam.rviz"/>
</launch>
