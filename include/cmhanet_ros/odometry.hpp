#pragma once
// The ROS-free odometry library (include/cmhanet/odometry/) as the ROS wrapper
// uses it: the wrapper converts messages and parameters, the library tracks.
#include "cmhanet/odometry/base_frame.hpp"
#include "cmhanet/odometry/frame_odometry.hpp"
#include "cmhanet/odometry/keyframe_registration.hpp"
#include "cmhanet/odometry/keyframe_store.hpp"
#include "cmhanet/odometry/loop_closure.hpp"
#include "cmhanet/odometry/motion_guess.hpp"
#include "cmhanet/odometry/pose_uncertainty.hpp"

namespace cmhanet_ros {

using cmhanet::odometry::BaseFrameOdometry;
using cmhanet::odometry::BasePose;
using cmhanet::odometry::Covariance6;
using cmhanet::odometry::frameIdProblem;
using cmhanet::odometry::FrameOdometry;
using cmhanet::odometry::FrameOdometryOptions;
using cmhanet::odometry::GlobalRequest;
using cmhanet::odometry::Keyframe;
using cmhanet::odometry::KeyframeCheck;
using cmhanet::odometry::KeyframeRegistration;
using cmhanet::odometry::KeyframeRegistrationOptions;
using cmhanet::odometry::KeyframeStore;
using cmhanet::odometry::LoopClosure;
using cmhanet::odometry::LoopClosureOptions;
using cmhanet::odometry::MotionGuess;
using cmhanet::odometry::OdometryUpdate;
using cmhanet::odometry::poseFromXyzRpy;
using cmhanet::odometry::poseProblem;
using cmhanet::odometry::positionCovariance;
using cmhanet::odometry::RelocalisationAttempt;
using cmhanet::odometry::TrackingState;
using cmhanet::odometry::twistBetween;

}  // namespace cmhanet_ros
