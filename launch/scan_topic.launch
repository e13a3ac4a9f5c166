<!-- Topic mode: map LaserScans from any driver (urg_node, hokuyo_node, ...).
     roslaunch fuzzy_slam scan_topic.launch scan:=/scan odom_frame:=odom rviz:=true -->
<launch>
  <arg name="scan" default="scan"/>
  <arg name="rviz" default="false"/>
  <arg name="map_frame" default="map"/>
  <arg name="odom_frame" default="odom"/>        <!-- "" = no odometry (then motion_model must not be odometry) -->
  <arg name="base_frame" default="base_link"/>
  <arg name="sensor_profile" default="auto"/>    <!-- auto: picked from the first scans -->
  <arg name="motion_model" default="odometry"/>
  <arg name="params_file" default=""/>
  <arg name="standalone" default="false"/>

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
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find fuzzy_slam)/rviz/fuzzy_slam.rviz"/>
</launch>
