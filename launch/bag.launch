<!-- Replay a bag (LaserScan on /scan, odometry on /tf) with /clock and map it.
     Make one from a log with:  rosrun fuzzy_slam log_to_rosbag LOG OUT.bag
     roslaunch fuzzy_slam bag.launch bag:=/tmp/intel.bag rviz:=true
     (sensor_profile auto: picked from the first scans; sick_lms for a CARMEN log's SICK) -->
<launch>
  <arg name="bag" doc="bag file to play (required)"/>
  <arg name="rate" default="1.0" doc="playback rate factor"/>
  <arg name="start_delay" default="1.0" doc="seconds before playing, so that the nodelet subscribes first"/>
  <arg name="rviz" default="false" doc="open rviz with rviz/fuzzy_slam.rviz"/>
  <arg name="scan" default="scan" doc="topic of the LaserScans to map"/>
  <arg name="map_frame" default="map" doc="frame of the map, pose and trajectory"/>
  <arg name="odom_frame" default="odom" doc="odometry frame; empty: no odometry (map -> base_frame is broadcast, motion_model must not be odometry)"/>
  <arg name="base_frame" default="base_link" doc="robot base frame"/>
  <arg name="sensor_profile" default="auto" doc="auto (picked from the first scans), urg04lx, utm30lx, sick_lms or custom"/>
  <arg name="motion_model" default="odometry" doc="odometry, cmd_vel, constant_velocity or none"/>
  <arg name="params_file" default="" doc="optional YAML file of further parameters (any ~name, e.g. registration: {window_xy: 0.2})"/>
  <arg name="standalone" default="false" doc="true: run fuzzy_slam_node instead of a nodelet in its own manager"/>

  <param name="use_sim_time" value="true"/>
  <include file="$(find fuzzy_slam)/launch/fuzzy_slam.launch.xml">
    <arg name="input_mode" value="topic"/>
    <arg name="scan_topic" value="$(arg scan)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="odom_frame" value="$(arg odom_frame)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="sensor_profile" value="$(arg sensor_profile)"/>
    <arg name="motion_model" value="$(arg motion_model)"/>
    <arg name="params_file" value="$(arg params_file)"/>
    <arg name="standalone" value="$(arg standalone)"/>
  </include>
  <node pkg="rosbag" type="play" name="player"
        args="--clock --rate $(arg rate) --delay $(arg start_delay) $(arg bag)"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find fuzzy_slam)/rviz/fuzzy_slam.rviz"/>
</launch>
