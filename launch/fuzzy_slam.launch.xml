<!-- The fuzzy_slam nodelet with its parameters, shared by urg04lx.launch,
     scan_topic.launch, bag.launch and localization.launch (which set the input side). Loaded into
     its own nodelet manager, or as the standalone fuzzy_slam_node. -->
<launch>
  <arg name="input_mode" default="topic"/>           <!-- topic | driver -->
  <arg name="port" default="/dev/ttyACM0"/>          <!-- driver mode, serial -->
  <arg name="ip_address" default=""/>                <!-- driver mode, Ethernet/TCP -->
  <arg name="ip_port" default="10940"/>
  <arg name="scan_topic" default="scan"/>
  <arg name="map_frame" default="map"/>
  <arg name="odom_frame" default="odom"/>            <!-- "" = no odometry -->
  <arg name="base_frame" default="base_link"/>
  <arg name="laser_frame" default="laser"/>
  <arg name="laser_pose_from_tf" default="true"/>
  <arg name="laser_x" default="0.0"/>
  <arg name="laser_y" default="0.0"/>
  <arg name="laser_yaw" default="0.0"/>
  <arg name="sensor_profile" default="auto"/>        <!-- auto (from the scans) | urg04lx | utm30lx | sick_lms | custom -->
  <arg name="motion_model" default="odometry"/>      <!-- odometry | cmd_vel | constant_velocity | none -->
  <arg name="map_update_interval" default="2.0"/>
  <arg name="mode" default="mapping"/>               <!-- mapping | localization (needs state_file) -->
  <arg name="state_file" default=""/>                <!-- a saved state (~save_state) -->
  <arg name="params_file" default=""/>               <!-- optional YAML with more parameters -->
  <arg name="standalone" default="false"/>           <!-- true: fuzzy_slam_node, no manager -->
  <arg name="manager" default="fuzzy_slam_manager"/>
  <arg name="node_name" default="fuzzy_slam"/>

  <!-- The nodelet's private parameters (~name), set once for either host. -->
  <group ns="$(arg node_name)">
    <param name="input_mode" value="$(arg input_mode)"/>
    <param name="port" value="$(arg port)"/>
    <param name="ip_address" value="$(arg ip_address)"/>
    <param name="ip_port" value="$(arg ip_port)"/>
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="laser_frame" value="$(arg laser_frame)"/>
    <param name="laser_pose_from_tf" value="$(arg laser_pose_from_tf)"/>
    <param name="laser_x" value="$(arg laser_x)"/>
    <param name="laser_y" value="$(arg laser_y)"/>
    <param name="laser_yaw" value="$(arg laser_yaw)"/>
    <param name="map_update_interval" value="$(arg map_update_interval)"/>
    <param name="sensor/profile" value="$(arg sensor_profile)"/>
    <param name="mapper/motion_model" value="$(arg motion_model)"/>
    <param name="mapper/mode" value="$(arg mode)"/>
    <param if="$(eval arg('state_file') != '')" name="state_file" value="$(arg state_file)"/>
    <rosparam if="$(eval arg('params_file') != '')" command="load" file="$(arg params_file)"/>
  </group>

  <node unless="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg manager)"
        args="manager" output="screen"/>
  <node unless="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg node_name)"
        args="load fuzzy_slam/FuzzySlamNodelet $(arg manager)" output="screen">
    <remap from="scan" to="$(arg scan_topic)"/>
  </node>
  <node if="$(arg standalone)" pkg="fuzzy_slam" type="fuzzy_slam_node" name="$(arg node_name)"
        output="screen">
    <remap from="scan" to="$(arg scan_topic)"/>
  </node>
</launch>
