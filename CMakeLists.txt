cmake_minimum_required(VERSION 3.10)
project(fuzzy_slam)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# No fused multiply-add contraction, also where the target CPU has FMA
# (-march=native): the vector paths do the scalar paths' float operations
# as written, which their bit-for-bit tests check.
add_compile_options(-ffp-contract=off)

set(ROS_DEPS
  roscpp nodelet tf2 tf2_ros tf2_geometry_msgs sensor_msgs nav_msgs geometry_msgs
  std_msgs std_srvs visualization_msgs diagnostic_updater diagnostic_msgs laser_geometry
  rosbag)
find_package(catkin REQUIRED COMPONENTS ${ROS_DEPS} message_generation)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(ZLIB REQUIRED)
# Bag chunks are bz2 or lz4: the bag structure check decompresses them.
find_package(BZip2 REQUIRED)
find_library(ROSLZ4_LIBRARY roslz4 REQUIRED)
find_package(mrpt-poses REQUIRED)
find_package(mrpt-obs REQUIRED)
find_package(mrpt-hwdrivers REQUIRED)
find_package(mrpt-graphslam REQUIRED)
find_package(Threads REQUIRED)

# The service types (srv/): save_map, save_state and load_state of the nodelet,
# teleport of the simulated robot (scripts/sim_ros_node.py).
add_service_files(FILES SaveMap.srv SaveState.srv LoadState.srv Teleport.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES fuzzy_slam_core
  CATKIN_DEPENDS ${ROS_DEPS} message_runtime)

# Debian's ROS 1 ships ROS 2's pluginlib / class_loader headers here.
include_directories(include ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR}
  /usr/include/pluginlib /usr/include/class_loader)

# --- ROS-free core: confidence model, fuzzy grid, local maps, Cuckoo search,
# registration, mapper, loop closure. Depends on the standard library, Eigen
# and MRPT's graph-slam solver.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp)
add_library(fuzzy_slam_core ${CORE_SOURCES})
target_include_directories(fuzzy_slam_core PUBLIC include ${EIGEN3_INCLUDE_DIR})
# The pose graph of loop closure is solved by MRPT's graph-slam (pose_graph.h).
target_link_libraries(fuzzy_slam_core mrpt::graphslam)

# --- io: log readers and result writers (core + MRPT obs + OpenCV + rosbag).
file(GLOB IO_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
if(IO_SOURCES)
  add_library(fuzzy_slam_io ${IO_SOURCES})
  target_link_libraries(fuzzy_slam_io fuzzy_slam_core mrpt::obs mrpt::poses
    ${OpenCV_LIBS} ZLIB::ZLIB BZip2::BZip2 ${ROSLZ4_LIBRARY} ${catkin_LIBRARIES})
  target_include_directories(fuzzy_slam_io PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()

# --- ROS layer: the nodelet and its pieces.
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS src/ros/*.cpp)
list(FILTER ROS_SOURCES EXCLUDE REGEX ".*_main\\.cpp$")
if(ROS_SOURCES)
  add_library(fuzzy_slam_nodelet ${ROS_SOURCES})
  target_link_libraries(fuzzy_slam_nodelet fuzzy_slam_core fuzzy_slam_io mrpt::hwdrivers
    mrpt::obs ${catkin_LIBRARIES} Threads::Threads)
  add_dependencies(fuzzy_slam_nodelet ${PROJECT_NAME}_generate_messages_cpp)
  install(TARGETS fuzzy_slam_nodelet
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/src/ros/fuzzy_slam_node_main.cpp)
  add_executable(fuzzy_slam_node src/ros/fuzzy_slam_node_main.cpp)
  target_link_libraries(fuzzy_slam_node ${catkin_LIBRARIES})
  install(TARGETS fuzzy_slam_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# --- tools
file(GLOB TOOL_SOURCES CONFIGURE_DEPENDS src/tools/*.cpp)
foreach(src ${TOOL_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} fuzzy_slam_core fuzzy_slam_io ${OpenCV_LIBS})
  if(TARGET fuzzy_slam_nodelet)  # message conversions (log_to_rosbag)
    target_link_libraries(${name} fuzzy_slam_nodelet)
  endif()
  target_include_directories(${name} PRIVATE ${OpenCV_INCLUDE_DIRS})
endforeach()

# --- benchmarks (Google Benchmark)
find_package(benchmark QUIET)
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
if(benchmark_FOUND)
  foreach(src ${BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} fuzzy_slam_core fuzzy_slam_io benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE FUZZY_SLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
endif()

install(TARGETS fuzzy_slam_core
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# --- tests: one gtest per test/test_*.cpp, one rostest per test/*.test
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  file(GLOB GTEST_SOURCES CONFIGURE_DEPENDS test/test_*.cpp)
  foreach(src ${GTEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    catkin_add_gtest(${name} ${src} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    # gtest_main is a static library: a test with its own main() (ros::init)
    # keeps it, the others get gtest's.
    target_link_libraries(${name} fuzzy_slam_core gtest_main)
    if(TARGET fuzzy_slam_io)
      target_link_libraries(${name} fuzzy_slam_io ${OpenCV_LIBS})
    endif()
    if(TARGET fuzzy_slam_nodelet)
      target_link_libraries(${name} fuzzy_slam_nodelet)
    endif()
    target_compile_definitions(${name} PRIVATE
      FUZZY_SLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
  file(GLOB ROSTESTS CONFIGURE_DEPENDS test/*.test)
  foreach(t ${ROSTESTS})
    add_rostest(${t})
  endforeach()
endif()
