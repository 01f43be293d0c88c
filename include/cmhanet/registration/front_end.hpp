#pragma once
// The part of registration that differs between the front ends: what a frame
// needs beyond its geometry, and how two frames' features are matched. The
// geometry, the estimators, ICP and the success test are shared (Registrar).
#include <memory>
#include <string>

#include "cmhanet/features/correspondence.hpp"
#include "cmhanet/geometry/depth_projection.hpp"
#include "cmhanet/geometry/rgbd_frame.hpp"

namespace cmhanet {

namespace model {
class CmhanetModel;
}  // namespace model

struct PreparedFrame;
struct RegistrationOptions;
enum class Estimator;
enum class FrontEnd;

class FeatureFrontEnd {
 public:
  virtual ~FeatureFrontEnd() = default;

  /// Which front end this is, as results report it.
  virtual FrontEnd kind() const = 0;
  /// The estimator that suits its matches (RegistrationOptions::estimator "auto").
  virtual Estimator defaultEstimator() const = 0;
  /// Whether the feature grid needs FPFH (normals and descriptors).
  virtual bool describesGeometry() const = 0;
  /// Whether it registers a bare point cloud (no colour image).
  virtual bool registersClouds() const = 0;
  /// Adds what matching needs beyond the geometry to `prepared`: `points`, the
  /// frame's back-projection with `depth`.
  virtual void describe(const RgbdFrame& frame, const Points& points, const DepthOptions& depth,
                        PreparedFrame& prepared) const = 0;
  /// Why these frames cannot be matched (empty when they can).
  virtual std::string unmatchable(const PreparedFrame& source, const PreparedFrame& target) const = 0;
  virtual Correspondences match(const PreparedFrame& source, const PreparedFrame& target) const = 0;
  /// What a match of dominant plane to dominant plane counts for in RANSAC's
  /// support, given the configured RegistrationOptions::plane_vote.
  virtual double ransacPlaneVote(double configured) const = 0;
  /// LGR's acceptance radius (metres), or `fallback` when the front end has none of its own.
  virtual double acceptanceRadius(double fallback) const { return fallback; }
  /// The frame as a store keeps it (FeatureFrontEnd may drop what it can build again).
  virtual std::shared_ptr<const PreparedFrame> forStorage(const std::shared_ptr<const PreparedFrame>& frame) const {
    return frame;
  }
  /// The loaded network, or null.
  virtual const model::CmhanetModel* network() const { return nullptr; }
};

/// The front end RegistrationOptions::method names: "classical" (FPFH) or
/// "cmhanet" (loads model_path; throws model::ModelError when it cannot).
std::unique_ptr<const FeatureFrontEnd> makeFrontEnd(const RegistrationOptions& options);

}  // namespace cmhanet
