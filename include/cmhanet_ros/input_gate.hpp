#pragma once
// Subscriptions whose callbacks pass a gate that the nodelet's destructor
// closes. Why: when the nodelet manager exits (ros::shutdown), roscpp's
// unsubscribe returns at once without removing the callback or waiting for one
// in progress (TopicManager::unsubscribe while shutting down), and the manager's
// threads may still run queued callbacks while the nodelet is destroyed
// (ThreadSanitizer saw one inside a message_filters::Subscriber being
// destroyed). close() waits for the callbacks in progress; later ones do
// nothing. The gate's state lives as long as the last callback that holds it.
#include <ros/console.h>
#include <ros/node_handle.h>
#include <ros/subscriber.h>

#include <boost/function.hpp>
#include <boost/shared_ptr.hpp>
#include <functional>
#include <memory>
#include <shared_mutex>
#include <string>
#include <utility>

namespace cmhanet_ros {

class InputGate {
 public:
  template <typename M>
  ros::Subscriber subscribe(ros::NodeHandle& nh, const std::string& topic, uint32_t queue_size,
                            std::function<void(const boost::shared_ptr<const M>&)> callback) {
    return nh.subscribe<M>(
        topic, queue_size,
        boost::function<void(const boost::shared_ptr<const M>&)>(
            [state = state_, topic, callback = std::move(callback)](const boost::shared_ptr<const M>& m) {
              std::shared_lock<std::shared_mutex> pass(state->mutex);
              if (state->closed) return;
              // The callbacks catch what they expect; whatever else a message
              // provokes stops here, never in the manager shared with the driver.
              try {
                callback(m);
              } catch (const std::exception& e) {
                ROS_ERROR_STREAM_THROTTLE(5.0, "message on " << topic << " dropped: " << e.what());
              } catch (...) {
                ROS_ERROR_STREAM_THROTTLE(5.0, "message on " << topic << " dropped: unknown error");
              }
            }));
  }

  /// Waits for the callbacks in progress; from then on the callbacks do nothing.
  void close() {
    std::unique_lock<std::shared_mutex> lock(state_->mutex);
    state_->closed = true;
  }

 private:
  struct State {
    std::shared_mutex mutex;
    bool closed = false;
  };
  std::shared_ptr<State> state_ = std::make_shared<State>();
};

}  // namespace cmhanet_ros
