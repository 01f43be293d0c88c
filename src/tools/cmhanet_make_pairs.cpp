// cmhanet_make_pairs: writes a pairs file (same format as the benchmark's)
// for a dataset folder with ground-truth poses.
#include <fstream>
#include <iomanip>
#include <iostream>

#include "arguments.hpp"
#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/voxel_grid.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "frame_source.hpp"

using namespace cmhanet;

int main(int argc, char** argv) {
  const std::string usage =
      "usage: cmhanet_make_pairs --frames DIR --gaps 1,5,10 [--stride S] --out FILE\n"
      "For every gap g, pairs (i, i+g) with i stepping by S (default 10) over the folder's frames.\n"
      "Overlap = fraction of frame-i points (5 cm voxels) with a frame-j point within 5 cm after T_j_i.\n";
  const tools::Arguments args(argc, argv, usage, {"frames", "gaps", "stride", "out"}, {});
  return tools::runGuarded([&] {
    const auto dataset = openRgbdDataset(args.required("frames"));
    const int stride = args.integer("stride", 10, 1);
    std::vector<int> gaps;
    for (const std::string& g : args.list("gaps")) gaps.push_back(args.integerFrom("--gaps", g, 1, 1 << 30));
    std::ofstream out(args.required("out"));
    if (!out) throw InputError("out", "cannot write '" + args.text("out", "") + "'");
    const DepthOptions depth;
    out << std::fixed;
    for (int gap : gaps) {
      for (size_t a = 0; a + gap < dataset->size(); a += stride) {
        const RgbdFrame fi = dataset->load(a), fj = dataset->load(a + gap);
        if (!fi.pose || !fj.pose)
          throw InputError("pose", "frame " + fi.frame_id + " or " + fj.frame_id + " has no pose");
        const Eigen::Matrix4d T = fj.pose->inverse() * *fi.pose;
        const double overlap = overlapRatio(gridSubsample(depthToPoints(fi, depth).points, 0.05f),
                                            gridSubsample(depthToPoints(fj, depth).points, 0.05f), T);
        out << dataset->frameNumber(a) << " " << dataset->frameNumber(a + gap) << " " << std::setprecision(3) << overlap
            << std::setprecision(8);
        for (int k = 0; k < 16; ++k) out << " " << T(k / 4, k % 4);
        out << "\n";
      }
    }
    return 0;
  });
}
