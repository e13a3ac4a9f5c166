<!-- Driver mode: the nodelet drives a Hokuyo URG-04LX itself (MRPT CHokuyoURG),
     publishes its scans on `scan` and maps them; reconnects when it is unplugged.
     roslaunch fuzzy_slam urg04lx.launch port:=/dev/ttyACM0 rviz:=true
     roslaunch fuzzy_slam urg04lx.launch ip_address:=192.168.0.10 ip_port:=10940
     Without odometry (the default: a hand-held or unknown robot) the nodelet
     broadcasts map -> base_link and predicts motion at constant velocity. -->
<launch>
  <arg name="port" default="/dev/ttyACM0" doc="serial device of the Hokuyo (used when ip_address is empty)"/>
  <arg name="ip_address" default="" doc="Ethernet / TCP address of the Hokuyo; empty: serial port"/>
  <arg name="ip_port" default="10940" doc="TCP port of the Hokuyo"/>
  <arg name="rviz" default="false" doc="open rviz with rviz/fuzzy_slam.rviz"/>
  <arg name="map_frame" default="map" doc="frame of the map, pose and trajectory"/>
  <arg name="odom_frame" default="" doc="odometry frame; empty: no odometry (map -> base_frame is broadcast, motion_model must not be odometry)"/>
  <arg name="base_frame" default="base_link" doc="robot base frame"/>
  <arg name="laser_frame" default="laser" doc="frame of the scans the driver publishes"/>
  <!-- Laser mount on the base, used (and broadcast) unless laser_pose_from_tf. -->
  <arg name="laser_pose_from_tf" default="false" doc="take the laser mount from tf (base_frame -> laser_frame) instead of laser_x/y/yaw"/>
  <arg name="laser_x" default="0.0" doc="laser mount on the base (m), broadcast on /tf_static unless laser_pose_from_tf"/>
  <arg name="laser_y" default="0.0" doc="laser mount on the base (m)"/>
  <arg name="laser_yaw" default="0.0" doc="laser mount on the base (rad)"/>
  <arg name="sensor_profile" default="urg04lx" doc="urg04lx, utm30lx, sick_lms or custom"/>
  <arg name="motion_model" default="constant_velocity" doc="odometry, cmd_vel, constant_velocity or none"/>
  <arg name="params_file" default="" doc="optional YAML file of further parameters (any ~name, e.g. registration: {window_xy: 0.2})"/>
  <arg name="standalone" default="false" doc="true: run fuzzy_slam_node instead of a nodelet in its own manager"/>

  <include file="$(find fuzzy_slam)/launch/fuzzy_slam.launch.xml">
    <arg name="input_mode" value="driver"/>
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
    <arg name="sensor_profile" value="$(arg sensor_profile)"/>
    <arg name="motion_model" value="$(arg motion_model)"/>
    <arg name="params_file" value="$(arg params_file)"/>
    <arg name="standalone" value="$(arg standalone)"/>
  </include>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find fuzzy_slam)/rviz/fuzzy_slam.rviz"/>
</launch>
