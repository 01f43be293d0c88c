// registration_node: the RegistrationNodelet in a process of its own, for
// users who do not run a nodelet manager.
#include <nodelet/loader.h>
#include <ros/ros.h>

int main(int argc, char** argv) {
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
