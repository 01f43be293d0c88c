// registration_node: the RegistrationNodelet in a process of its own, for
// users who do not run a nodelet manager.
#include <nodelet/loader.h>
#include <ros/ros.h>

#include <cstring>
#include <iostream>

#include "cmhanet_ros/node_parameters.hpp"

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "--parameters") == 0) {  // the node's and the registrar's tables
    std::cout << cmhanet_ros::parametersJson() << "\n";
    return 0;
  }
  ros::init(argc, argv, "cmhanet_registration");
  nodelet::Loader loader;
  nodelet::M_string remappings(ros::names::getRemappings());
  nodelet::V_string args(argv + 1, argv + argc);
  if (!loader.load(ros::this_node::getName(), "cmhanet_ros/RegistrationNodelet", remappings, args)) {
    ROS_FATAL("could not load cmhanet_ros/RegistrationNodelet: is the package built and sourced?");
    return 1;
  }
  ros::spin();
  return 0;
}
