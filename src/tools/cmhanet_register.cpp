// cmhanet_register: registers two frames of a dataset folder and prints
// T_target_source with the registration statistics.
#include <iomanip>
#include <iostream>

#include "arguments.hpp"
#include "bench_table.hpp"
#include "cmhanet/core/errors.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "frame_source.hpp"

using namespace cmhanet;

namespace {

const std::string kUsage =
    std::string(
        "usage: cmhanet_register --frames DIR --source I --target J [--json] [--dump DIR] [options]\n"
        "Registers frame I (source) onto frame J (target) and prints T_target_source.\n"
        "DIR holds 7-Scenes/3DMatch frames, a TUM sequence or 3DMatch fragments.\n"
        "--dump DIR (cmhanet): writes source.pt, target.pt, match.pt (torch.load-able).\n\n") +
    tools::registrationUsage();

nlohmann::json resultJson(const RegistrationResult& r) {
  nlohmann::json j;
  j["T_target_source"] = nlohmann::json::array();
  for (int row = 0; row < 4; ++row)
    j["T_target_source"].push_back(
        {r.T_target_source(row, 0), r.T_target_source(row, 1), r.T_target_source(row, 2), r.T_target_source(row, 3)});
  j["success"] = r.success;
  j["message"] = r.message;
  j["front_end"] = toString(r.front_end);
  j["rejection"] = toString(r.rejection);
  j["failed_terms"] = successTermNames(r.failed_terms);
  j["correspondences"] = r.correspondences.size();
  j["inliers"] = r.inliers;
  j["inlier_ratio"] = r.inlier_ratio;
  j["overlap"] = r.overlap;
  // The rest of the success test's evidence (RegistrationOptions), so a rejection can be read term by term.
  j["fitness"] = r.fitness;
  j["rmse"] = r.rmse;
  j["free_space"] = r.free_space;
  j["structure_overlap"] = r.structure_overlap;
  j["colour_agreement"] = r.colour_agreement;        // NaN (not judged) is written as null
  j["rival_fitness_ratio"] = r.rival_fitness_ratio;  // null: the uniqueness check did not run
  j["confidence"] = r.confidence;                    // null: no confidence beside the model file
  j["time_s"] = r.totalSeconds();
  for (const auto& t : r.timings) j["timings_s"][t.stage] = t.seconds;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  const tools::Arguments args(argc, argv, kUsage,
                              tools::merged({"frames", "source", "target", "dump"}, tools::kRegistrationOptions),
                              tools::merged({"json"}, tools::kRegistrationSwitches));
  return tools::runGuarded([&] {
    const Registrar registrar(tools::registrationOptions(args));
    auto source = tools::FrameSource::open(args.required("frames"), registrar.options().depth);
    const int i = args.integerFrom("--source", args.required("source"), 0, 1 << 30);
    const int j = args.integerFrom("--target", args.required("target"), 0, 1 << 30);
    source->load(i);
    source->load(j);
    const PreparedFrame s = source->prepare(i, registrar), t = source->prepare(j, registrar);
    RegistrationResult result = registrar.align(s, t);
    if (args.has("dump")) {
      const auto* network = registrar.network();
      if (!network) throw InputError("dump", "needs --method cmhanet");
      const std::string dir = args.text("dump", ".");
      network->dump(*s.encoding, dir + "/source.pt");
      network->dump(*t.encoding, dir + "/target.pt");
      network->dumpMatch(*s.encoding, *t.encoding, dir + "/match.pt");
    }
    std::vector<StageTiming> timings = s.timings;
    accumulateTimings(timings, t.timings);
    accumulateTimings(timings, result.timings);
    result.timings = std::move(timings);

    nlohmann::json out = resultJson(result);
    if (const auto* network = registrar.network()) {
      // What a stored keyframe keeps, and what the frame holds while it is matched.
      out["encoding_bytes"] = network->encodingBytes(*network->compact(s.encoding));
      out["working_bytes"] = network->encodingBytes(*s.encoding);
      out["model"] = network->path();
    }
    const auto pose_i = source->pose(i), pose_j = source->pose(j);
    if (pose_i && pose_j) {
      const Eigen::Matrix4d truth = pose_j->inverse() * *pose_i;
      out["ground_truth"] = {{"rre_deg", rotationErrorDeg(result.T_target_source, truth)},
                             {"rte_m", translationErrorM(result.T_target_source, truth)},
                             {"registered", isRegistered(result.T_target_source, truth)},
                             {"inlier_ratio", inlierRatio(result.correspondences, truth)}};
    }
    if (args.has("json")) {
      std::cout << out.dump(2) << "\n";
    } else {
      std::cout << "T_target_source (frame " << i << " into frame " << j << "):\n"
                << std::fixed << std::setprecision(6) << result.T_target_source << "\n";
      std::cout << std::setprecision(3) << "success: " << (result.success ? "yes" : "no") << " (" << result.message
                << ")\nfront end: " << toString(result.front_end) << "\nconfidence (p right): " << result.confidence
                << "\ncorrespondences: " << result.correspondences.size() << ", inliers: " << result.inliers << " ("
                << 100.0 * result.inlier_ratio << " %)\noverlap: " << result.overlap
                << "\ntime: " << 1000.0 * result.totalSeconds() << " ms (";
      for (const auto& st : result.timings) std::cout << " " << st.stage << " " << 1000.0 * st.seconds;
      std::cout << " )\n";
      if (out.contains("ground_truth"))
        std::cout << "error vs ground truth: rotation " << out["ground_truth"]["rre_deg"].get<double>()
                  << " deg, translation " << out["ground_truth"]["rte_m"].get<double>() << " m\n";
    }
    return result.success ? 0 : 1;
  });
}
