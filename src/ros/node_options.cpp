#include "cmhanet_ros/node_options.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "cmhanet/errors.hpp"
#include "cmhanet_ros/base_frame.hpp"

namespace cmhanet_ros {

NodeOptions loadNodeOptions(const ros::NodeHandle& pnh) {
  NodeOptions o;
  pnh.param("frame_id", o.frame_id, o.frame_id);
  pnh.param("odom_frame_id", o.odom_frame_id, o.odom_frame_id);
  pnh.param("guess_frame_id", o.guess_frame_id, o.guess_frame_id);
  pnh.param("wait_for_transform_duration", o.wait_for_transform_duration, o.wait_for_transform_duration);
  pnh.param("publish_null_when_lost", o.publish_null_when_lost, o.publish_null_when_lost);
  std::string initial_pose;
  pnh.param("initial_pose", initial_pose, initial_pose);
  if (!initial_pose.empty()) {
    std::istringstream in(initial_pose);
    double v[6];
    for (double& x : v)
      if (!(in >> x) || !std::isfinite(x))
        throw cmhanet::InputError("initial_pose",
                                  "expected \"x y z roll pitch yaw\" (m, rad), got '" + initial_pose + "'");
    o.initial_pose = poseFromXyzRpy(v[0], v[1], v[2], v[3], v[4], v[5]);
  }
  pnh.param("publish_tf", o.publish_tf, o.publish_tf);
  pnh.param("subscribe_cloud", o.subscribe_cloud, o.subscribe_cloud);
  pnh.param("rgb/image_transport", o.rgb_transport, o.rgb_transport);
  pnh.param("depth/image_transport", o.depth_transport, o.depth_transport);
  if (o.rgb_transport != "raw" && o.rgb_transport != "compressed")
    throw cmhanet::InputError("rgb/image_transport", "expected raw or compressed, got '" + o.rgb_transport + "'");
  if (o.depth_transport != "raw" && o.depth_transport != "compressedDepth")
    throw cmhanet::InputError("depth/image_transport",
                              "expected raw or compressedDepth, got '" + o.depth_transport + "'");
  pnh.param("approx_sync", o.approx_sync, o.approx_sync);
  pnh.param("approx_sync_max_interval", o.approx_sync_max_interval, o.approx_sync_max_interval);
  pnh.param("topic_queue_size", o.topic_queue_size, o.topic_queue_size);
  pnh.param("sync_queue_size", o.sync_queue_size, o.sync_queue_size);
  pnh.param("model", o.model, o.model);
  if (o.model == "none") o.model.clear();  // roslaunch cannot pass an empty arg from the command line
  int max_keyframes = static_cast<int>(o.max_keyframes);
  pnh.param("max_keyframes", max_keyframes, max_keyframes);
  pnh.param("warn_period", o.warn_period, o.warn_period);
  pnh.param("marker_target_offset", o.marker_target_offset, o.marker_target_offset);

  auto& r = o.registration;
  // method "auto": the network when a model file is given, else the classical front end.
  std::string method = "auto";
  pnh.param("method", method, method);
  if (method != "auto" && method != "classical" && method != "cmhanet")
    throw cmhanet::InputError("method", "expected auto, classical or cmhanet, got '" + method + "'");
  r.method = method == "auto" ? (o.model.empty() ? "classical" : "cmhanet") : method;
  r.model_path = o.model;
  pnh.param("device", r.device, r.device);
  // estimator "" = the front end's own: LGR for the network's grouped matches, RANSAC for FPFH.
  std::string estimator;
  pnh.param("estimator", estimator, estimator);
  r.estimator = estimator.empty() ? (r.method == "cmhanet" ? cmhanet::Estimator::Lgr : cmhanet::Estimator::Ransac)
                                  : cmhanet::estimatorFromString(estimator);
  double voxel = r.voxel, icp_voxel = r.icp_voxel;
  pnh.param("voxel", voxel, voxel);
  pnh.param("icp_voxel", icp_voxel, icp_voxel);
  cmhanet::setVoxelSizes(r, static_cast<float>(voxel), static_cast<float>(icp_voxel));
  double value = r.depth.depth_min;
  pnh.param("depth_min", value, value);
  r.depth.depth_min = static_cast<float>(value);
  value = r.depth.depth_max;
  pnh.param("depth_max", value, value);
  r.depth.depth_max = static_cast<float>(value);
  pnh.param("refine_icp", r.refine_icp, r.refine_icp);
  pnh.param("icp_anchor_weight", r.icp_anchor_weight, r.icp_anchor_weight);
  pnh.param("icp_degeneracy", r.icp.degeneracy_ratio, r.icp.degeneracy_ratio);
  pnh.param("threads", r.threads, r.threads);
  pnh.param("min_inliers", r.min_inliers, r.min_inliers);
  pnh.param("min_overlap", r.min_overlap, r.min_overlap);
  pnh.param("min_inlier_ratio", r.min_inlier_ratio, r.min_inlier_ratio);
  pnh.param("min_fitness", r.min_fitness, r.min_fitness);
  pnh.param("max_rmse", r.max_rmse, r.max_rmse);
  pnh.param("max_free_space", r.max_free_space, r.max_free_space);
  pnh.param("min_structure_overlap", r.min_structure_overlap, r.min_structure_overlap);
  pnh.param("min_colour_agreement", r.min_colour_agreement, r.min_colour_agreement);
  pnh.param("plane_vote", r.lgr.plane_vote, r.lgr.plane_vote);
  pnh.param("lgr_hypotheses", r.lgr.hypotheses, r.lgr.hypotheses);
  pnh.param("lgr_consensus_seeds", r.lgr.consensus.seeds, r.lgr.consensus.seeds);
  pnh.param("lgr_consensus_matches", r.lgr.consensus.max_matches, r.lgr.consensus.max_matches);
  pnh.param("lgr_refine_candidates", r.lgr.refine_candidates, r.lgr.refine_candidates);
  pnh.param("hypothesis_min_overlap", r.hypothesis_min_overlap, r.hypothesis_min_overlap);
  pnh.param("ransac_second_opinion", r.ransac_second_opinion, r.ransac_second_opinion);
  pnh.param("refined_second_opinion", r.refined_second_opinion, r.refined_second_opinion);
  // Off in the node unless asked for: a look's answer is never claimed, and the
  // node uses claimed results only (tf, keyframe checks, relocalisation), so the
  // looks would cost a rejected check their four encodes for nothing; the
  // register service's estimate of a rejected pair is what they improve.
  pnh.param("rotated_looks_deg", r.rotated_looks_deg, 0.0);
  std::string ransac_score = cmhanet::ransacScoreName(r.ransac.geometric_score);
  pnh.param("ransac_score", ransac_score, ransac_score);
  r.ransac.geometric_score = cmhanet::geometricScoreFromString(ransac_score);
  pnh.param("ransac_free_space_penalty", r.ransac.free_space_penalty, r.ransac.free_space_penalty);
  pnh.param("classical_fallback", r.classical_fallback, r.classical_fallback);
  pnh.param("cross_check", r.cross_check, r.cross_check);
  pnh.param("register_cross_check", o.register_cross_check, o.register_cross_check);
  pnh.param("uniqueness_check", r.uniqueness.enabled, r.uniqueness.enabled);
  pnh.param("uniqueness_probe_deg", r.uniqueness.probe_deg, r.uniqueness.probe_deg);
  pnh.param("uniqueness_probe_m", r.uniqueness.probe_m, r.uniqueness.probe_m);
  pnh.param("uniqueness_fitness_ratio", r.uniqueness.fitness_ratio, r.uniqueness.fitness_ratio);

  auto& t = o.odometry;
  pnh.param("keyframe_delta_trans", t.keyframe_delta_trans, t.keyframe_delta_trans);
  pnh.param("keyframe_delta_angle", t.keyframe_delta_angle_deg, t.keyframe_delta_angle_deg);
  pnh.param("keyframe_min_inlier_fraction", t.keyframe_min_inlier_fraction, t.keyframe_min_inlier_fraction);
  pnh.param("lost_retry_seconds", t.lost_retry_seconds, t.lost_retry_seconds);
  pnh.param("lost_chain_interval", t.lost_chain_interval, t.lost_chain_interval);
  if (!(t.lost_retry_seconds >= 0.0)) throw cmhanet::InputError("lost_retry_seconds", "needs a value >= 0 (seconds)");
  if (!(t.lost_chain_interval >= 0.0)) throw cmhanet::InputError("lost_chain_interval", "needs a value >= 0 (seconds)");
  pnh.param("tracker_min_inlier_fraction", t.dense.min_inlier_fraction, t.dense.min_inlier_fraction);
  pnh.param("tracker_max_rmse", t.dense.max_rmse, t.dense.max_rmse);
  pnh.param("tracker_min_conditioning", t.dense.min_conditioning, t.dense.min_conditioning);
  pnh.param("tracker_finest_stride", t.dense.finest_stride, t.dense.finest_stride);
  pnh.param("tracker_photometric_weight", t.dense.photometric_weight, t.dense.photometric_weight);
  auto& n = t.step_noise;
  std::vector<double> noise{n.trans_m, n.trans_per_m, n.trans_per_rad, n.rot_rad, n.rot_per_rad};
  pnh.param("tracker_step_noise", noise, noise);
  if (noise.size() != 5 || std::any_of(noise.begin(), noise.end(), [](double v) { return !(v >= 0.0); }))
    throw cmhanet::InputError("tracker_step_noise", "needs 5 values >= 0: [m, m per m, m per rad, rad, rad per rad]");
  n = {noise[0], noise[1], noise[2], noise[3], noise[4]};
  t.dense.depth = r.depth;
  auto& k = o.keyframes;
  pnh.param("keyframe_check_max_translation", k.max_disagreement_m, k.max_disagreement_m);
  pnh.param("keyframe_check_max_rotation", k.max_disagreement_deg, k.max_disagreement_deg);
  pnh.param("keyframe_check_correct", k.correct, k.correct);
  int candidates = static_cast<int>(k.relocalise_candidates);
  pnh.param("relocalise_candidates", candidates, candidates);
  pnh.param("keyframe_check_nice", o.keyframe_check_nice, o.keyframe_check_nice);
  if (o.keyframe_check_nice < 0 || o.keyframe_check_nice > 19)
    throw cmhanet::InputError("keyframe_check_nice", "must be in [0, 19] (a lower priority than the node's)");

  if (max_keyframes < 1) throw cmhanet::InputError("max_keyframes", "must be >= 1");
  if (candidates < 0) throw cmhanet::InputError("relocalise_candidates", "must be >= 0 (0 = every keyframe)");
  if (!(t.dense.min_inlier_fraction > 0.0 && t.dense.min_inlier_fraction < 1.0))
    throw cmhanet::InputError("tracker_min_inlier_fraction", "must be in (0, 1)");
  if (!(t.dense.max_rmse > 0.0)) throw cmhanet::InputError("tracker_max_rmse", "must be > 0");
  if (!(t.dense.photometric_weight >= 0.0 && t.dense.photometric_weight < 1.0))
    throw cmhanet::InputError("tracker_photometric_weight", "must be in [0, 1)");
  if (t.dense.finest_stride < 1 || t.dense.finest_stride > 8)
    throw cmhanet::InputError("tracker_finest_stride", "must be in [1, 8]");
  if (o.topic_queue_size < 1 || o.sync_queue_size < 1)
    throw cmhanet::InputError("topic_queue_size/sync_queue_size", "must be >= 1");
  if (o.marker_target_offset.size() != 3) throw cmhanet::InputError("marker_target_offset", "needs [x, y, z]");
  o.max_keyframes = static_cast<size_t>(max_keyframes);
  k.relocalise_candidates = static_cast<size_t>(candidates);
  return o;
}

}  // namespace cmhanet_ros
