cmake_minimum_required(VERSION 3.16)
project(cmhanet_ros LANGUAGES CXX)
# catkin_lint (test/python/test_packaging.py): the executables under scripts/,
# bench/ and training/ are developer tools run from the source tree (build, test,
# benchmark, train); what a robot runs is installed below.
#catkin_lint: ignore uninstalled_script
# RViz is optional (the launch files' rviz:=true; make setup installs it): a
# robot that runs the node need not carry Qt and OGRE, so it is no exec_depend;
# depth_image_proc is only compared against (bench/depth_image_proc/), never run.
#catkin_lint: ignore launch_depend

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Its AVX2 and portable kernels must give the same bits: no fused multiply-add in
# the portable one, whatever -march a user builds with.
set_source_files_properties(src/core/compatibility_bits.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

set(CMHANET_ROS_DEPS roscpp nodelet pluginlib message_filters tf2_ros cv_bridge sensor_msgs nav_msgs
    visualization_msgs std_srvs diagnostic_updater pcl_conversions tf2_eigen)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs ${CMHANET_ROS_DEPS})
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PCL REQUIRED COMPONENTS common features io search kdtree sample_consensus segmentation)
find_package(OpenMP REQUIRED)
find_package(Ceres REQUIRED)  # the keyframe pose graph

add_message_files(FILES Correspondence.msg CorrespondenceArray.msg RegistrationStatus.msg)
add_service_files(FILES AddKeyframe.srv MapFile.srv Register.srv ResetPose.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES cmhanet_core cmhanet_model cmhanet_registration cmhanet_odometry cmhanet_ros_layer
  CATKIN_DEPENDS message_runtime std_msgs geometry_msgs ${CMHANET_ROS_DEPS}
)

# ---- core: ROS-free ---------------------------------------------------------
add_library(cmhanet_core
  src/core/point_cloud.cpp
  src/core/depth_projection.cpp
  src/core/voxel_grid.cpp
  src/core/normals.cpp
  src/core/fpfh.cpp
  src/core/kpconv_pyramid.cpp
  src/core/correspondence.cpp
  src/core/weighted_svd.cpp
  src/core/ransac.cpp
  src/core/local_to_global.cpp
  src/core/consensus_poses.cpp
  src/core/compatibility_bits.cpp
  src/core/icp.cpp
  src/core/metrics.cpp
  src/core/pose_probes.cpp
  src/core/visibility.cpp
  src/core/colour_agreement.cpp
  src/core/planes.cpp
  src/core/point_to_plane.cpp
  src/core/dense_tracker.cpp
  src/core/datasets.cpp
  src/core/image_codec.cpp
  src/core/fragments.cpp
  src/core/parameter_table.cpp
  src/core/file_hash.cpp
  src/core/compressed_frame.cpp
  src/core/appearance.cpp
)
# PUBLIC: what links the core compiles against its PCL types and definitions too.
#catkin_lint: ignore_once external_interface_path
target_include_directories(cmhanet_core PUBLIC include ${EIGEN3_INCLUDE_DIR} ${PCL_INCLUDE_DIRS})
target_compile_definitions(cmhanet_core PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(cmhanet_core PUBLIC ${OpenCV_LIBS} ${PCL_LIBRARIES} OpenMP::OpenMP_CXX)

# ---- model: the CMHANet runtime (libtorch) ----------------------------------
find_package(Torch REQUIRED)
find_package(nlohmann_json REQUIRED)
target_link_libraries(cmhanet_core PRIVATE nlohmann_json::nlohmann_json)
add_library(cmhanet_model src/model/cmhanet_model.cpp src/model/match_output.cpp)
target_include_directories(cmhanet_model PUBLIC include)
target_compile_options(cmhanet_model PRIVATE ${TORCH_CXX_FLAGS})
target_link_libraries(cmhanet_model PUBLIC cmhanet_core PRIVATE ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)

# ---- registration: Registrar over core + model -----------------------------
# The model runtime is not linked: loadModel() opens it when a model is given,
# so that the classical path never loads libtorch (built first all the same).
add_library(cmhanet_registration src/registration/registration.cpp src/registration/front_ends.cpp
            src/registration/confidence.cpp
            src/registration/success_test.cpp
            src/registration/registration_names.cpp src/registration/registration_parameters.cpp
            src/registration/model_loader.cpp)
target_link_libraries(cmhanet_registration PUBLIC cmhanet_core PRIVATE ${CMAKE_DL_LIBS} nlohmann_json::nlohmann_json)
add_dependencies(cmhanet_registration cmhanet_model)

# ---- odometry: ROS-free tracking, keyframes and their checks ------------------
# What the node and cmhanet_track share; the ROS wrapper below only converts.
add_library(cmhanet_odometry
  src/odometry/keyframe_store.cpp
  src/odometry/frame_odometry.cpp
  src/odometry/keyframe_registration.cpp
  src/odometry/pose_uncertainty.cpp
  src/odometry/base_frame.cpp
  src/odometry/motion_guess.cpp
  src/odometry/pose_graph.cpp
  src/odometry/loop_closure.cpp
  src/odometry/sequential_global.cpp
  src/odometry/map_archive.cpp
)
target_link_libraries(cmhanet_odometry PUBLIC cmhanet_registration PRIVATE Ceres::ceres)

# ---- ros: thin wrapper over the odometry library ------------------------------
add_library(cmhanet_ros_layer
  src/ros/compressed_image.cpp
  src/ros/frame_conversion.cpp
  src/ros/ros_output.cpp
  src/ros/display_publisher.cpp
  src/ros/input_monitor.cpp
  src/ros/node_options.cpp
  src/ros/node_parameters.cpp
  src/ros/parameter_reader.cpp
  src/ros/stamp_policy.cpp
)
# PUBLIC: the ROS layer's headers take ROS messages, so whatever includes them needs ROS's.
#catkin_lint: ignore_once external_interface_path
target_include_directories(cmhanet_ros_layer PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(cmhanet_ros_layer PUBLIC cmhanet_odometry ${catkin_LIBRARIES})
add_dependencies(cmhanet_ros_layer ${PROJECT_NAME}_generate_messages_cpp)

add_library(cmhanet_nodelets
  src/ros/registration_nodelet.cpp
  src/ros/nodelet_inputs.cpp
  src/ros/nodelet_tracking.cpp
  src/ros/nodelet_global.cpp
  src/ros/nodelet_map.cpp
  src/ros/nodelet_services.cpp
  src/ros/nodelet_status.cpp
  src/ros/point_cloud_xyzrgb_nodelet.cpp
)
target_link_libraries(cmhanet_nodelets cmhanet_ros_layer)

add_executable(registration_node src/ros/registration_node.cpp)
target_include_directories(registration_node PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(registration_node cmhanet_ros_layer ${catkin_LIBRARIES})

install(TARGETS cmhanet_ros_layer cmhanet_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS registration_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch config rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The shipped network (the tools' default, and what the launch files' model:= points at).
install(FILES models/cmhanet.pt models/cmhanet.confidence.json models/MODEL_CARD.md DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/models)
catkin_install_python(PROGRAMS scripts/replay_report.py scripts/play_when_subscribed.py scripts/static_transform.py
                      DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# The module replay_report.py imports from beside itself.
install(FILES scripts/trajectory.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/cmhanet_ros/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

# ---- python binding of the core, for training ------------------------------
set(Python3_EXECUTABLE /usr/bin/python3)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(cmhanet_py src/python/cmhanet_py.cpp)
target_link_libraries(cmhanet_py PRIVATE cmhanet_tools_common)
set_target_properties(cmhanet_py PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION})
# The replay report's pose errors (scripts/trajectory.py) use it in the install space too.
# (catkin_lint does not know the targets pybind11_add_module defines.)
#catkin_lint: ignore_once undefined_target
install(TARGETS cmhanet_py LIBRARY DESTINATION ${CATKIN_GLOBAL_PYTHON_DESTINATION})

# ---- tools ------------------------------------------------------------------
add_library(cmhanet_tools_common src/tools/arguments.cpp src/tools/bench_table.cpp src/tools/frame_source.cpp
            src/tools/stage_medians.cpp src/tools/shipped_model.cpp)
target_include_directories(cmhanet_tools_common PUBLIC src/tools)
target_link_libraries(cmhanet_tools_common PUBLIC cmhanet_registration nlohmann_json::nlohmann_json)
target_compile_definitions(cmhanet_tools_common PRIVATE
  CMHANET_SOURCE_MODEL="${CMAKE_CURRENT_SOURCE_DIR}/models/cmhanet.pt")

foreach(tool cmhanet_register cmhanet_bench cmhanet_make_pairs cmhanet_tracker_quality)
  add_executable(${tool} src/tools/${tool}.cpp)
  target_link_libraries(${tool} cmhanet_tools_common)
  install(TARGETS ${tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

# The node's odometry offline (ROS-free classes of the ROS layer).
add_executable(cmhanet_track src/tools/cmhanet_track.cpp)
target_link_libraries(cmhanet_track cmhanet_tools_common cmhanet_odometry)
install(TARGETS cmhanet_track RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(TARGETS cmhanet_core cmhanet_model cmhanet_registration cmhanet_odometry cmhanet_tools_common
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/cmhanet/ DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION}/cmhanet)

# ---- tests ------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  set(CMHANET_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/test/data)
  catkin_add_gtest(test_core
    test/gtest/test_depth_projection.cpp
    test/gtest/test_pyramid.cpp
    test/gtest/test_estimators.cpp
    test/gtest/test_icp.cpp
    test/gtest/test_metrics.cpp
    test/gtest/test_dense_tracker.cpp
    test/gtest/test_datasets.cpp
    test/gtest/test_image_codec.cpp
    test/gtest/test_registrar.cpp
    test/gtest/test_confidence.cpp
  )
  target_compile_definitions(test_core PRIVATE CMHANET_TEST_DATA="${CMHANET_TEST_DATA}"
    CMHANET_SOURCE_MODEL="${CMAKE_CURRENT_SOURCE_DIR}/models/cmhanet.pt")
  target_link_libraries(test_core cmhanet_registration gtest_main)

  catkin_add_gtest(test_model_output test/gtest/test_match_output.cpp)
  target_compile_options(test_model_output PRIVATE ${TORCH_CXX_FLAGS})
  target_link_libraries(test_model_output cmhanet_model ${TORCH_LIBRARIES} gtest_main)

  catkin_add_gtest(test_odometry test/gtest/test_frame_odometry.cpp test/gtest/test_pose_graph.cpp
                  test/gtest/test_map_archive.cpp)
  target_compile_definitions(test_odometry PRIVATE CMHANET_TEST_DATA="${CMHANET_TEST_DATA}")
  target_link_libraries(test_odometry cmhanet_odometry gtest_main)

  catkin_add_gtest(test_ros_layer test/gtest/test_ros_layer.cpp)
  target_compile_definitions(test_ros_layer PRIVATE CMHANET_TEST_DATA="${CMHANET_TEST_DATA}")
  target_link_libraries(test_ros_layer cmhanet_ros_layer gtest_main)

  find_package(rostest REQUIRED)
  add_rostest(test/rostest/replay.test)
  add_rostest(test/rostest/bad_input.test)
  add_rostest(test/rostest/load_unload.test)
  add_rostest(test/rostest/concurrency.test)
  add_rostest(test/rostest/sim_time_diagnostics.test)
  add_rostest(test/rostest/stress.test)
  add_rostest(test/rostest/services.test)
  add_rostest(test/rostest/compressed.test)
  add_rostest(test/rostest/unregistered.test)
  add_rostest(test/rostest/guess_frame.test)
  add_rostest(test/rostest/parameters.test)
  add_rostest(test/rostest/loop_closure.test)
endif()
