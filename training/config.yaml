# Every hyper-parameter of CMHANet lives here; export.py embeds this file in
# the TorchScript model so the C++ runtime never hard-codes one.
version: 1
data:
  sources:                   # training scenes; never a validation frame (redkitchen 700-999, tum-fr3-cabinet)
    - {frames: ../shared/data/7scenes-redkitchen, pairs: ../shared/data/pairs/redkitchen-train.txt, max_frame: 699}
    - {frames: ../shared/data/tum-fr1-rpy, pairs: ../shared/data/pairs/tum-fr1-rpy-train.txt, max_frame: 1000000}
  min_overlap: 0.1          # pairs below are dropped
  held_in_every: 25         # every 25th training pair is held in for periodic validation
  depth_min: 0.1
  depth_max: 4.0
augmentation:
  source_rotation_deg: 60.0  # random rotation of the source about its camera origin (wide: trained on small turns, the network comes to expect small turns)
  camera:                    # another lens and resolution (sensors.resample_camera)
    probability: 0.7
    fx: [450.0, 650.0]       # at 640 px width
    principal_shift: 20.0    # px
    half_resolution: 0.3     # share of 320x240 frames
  sensors: [kinect, realsense, tof]  # depth noise family, one drawn per frame (sensors.sensor_noise)
  synthetic_view:            # the target re-rendered from the source's own depth (exact T)
    probability: 0.5
    max_angle_deg: 60.0
    max_translation: 0.5     # m
    min_overlap: 0.2         # share of source pixels the new view must see
  color_jitter: 0.2          # brightness / contrast
  textureless: 0.3           # share of pairs whose two colour images are blurred to their low frequencies (data.without_texture; models/MODEL_CARD.md)
  textureless_blur: 12.0     # that blur's Gaussian sigma, pixels at 640 width
  planar: 0.25               # share of pairs whose frames keep only their 3-4 largest planes, textureless (training/planar_scene.py; models/MODEL_CARD.md)
  drop_patches: 3            # random rectangles of depth set to 0
  drop_patch_size: 60        # pixels at 640 width
pyramid:
  # Three stages from 5 cm (5 / 10 / 20 cm): a 2.5 cm stage would take most of
  # the encoder's time for no finer dense or superpoint level.
  num_stages: 3
  voxel: 0.05                # stage 0; stage s uses voxel * 2^s
  radius_factor: 2.5
  neighbor_limits: [36, 36, 38]
  dense_stage: 0             # dense (fine) correspondences on stage 0 points (5 cm)
image:
  width: 160                 # network input; features come out at half this size
  height: 120
model:
  stem: kpconv               # KPConv on the constant feature (models without this key: the old linear stem)
  kpconv_kernel_points: 15
  kpconv_sigma: 1.0          # influence radius in voxels of the stage
  backbone_dims: [32, 64, 128]
  dense_dim: 32
  hidden_dim: 64             # superpoint feature / attention width
  num_heads: 4
  image_dims: [16, 32, 48]
  image_dim: 32
  patch_size: 16             # dense points per superpoint patch (about 12 on average at 5 / 20 cm)
  rounds: 2                  # hybrid attention rounds (self -> aggregation -> cross)
  sigma_d: 0.2               # distance embedding scale (m)
  sigma_a: 15.0              # angle embedding scale (deg)
  angle_k: 1                 # one reference neighbour: the embedding stays linear and is folded into the keys (attention.py); 3 costs more time per frame
  image_branch: true         # ablation switch: images off
  aggregation_attention: true  # ablation switch: superpoints do not attend to the image (the image still trains them: cross-modal loss)
  hybrid_attention: true     # ablation switch: no attention (backbone features only)
  cross_geometry: false      # the paper's E^P, E^Q term in the cross-attention (absolute positions; off: no gain, why: doc/decisions/model-cross-geometry-term.md)
matching:
  sinkhorn_iterations: 20   # paper: L = 50; 20 ranks the same top-k at 2/5 of the time
  superpoint_matches: 128   # GeoTransformer takes 256; more register no more training-scene pairs, with fewer inliers (why: doc/decisions/model-superpoint-matches.md)
  fine_topk: 3
  fine_confidence: 0.05
  acceptance_radius: 0.1
loss:
  positive_margin: 0.1
  negative_margin: 1.4
  log_scale: 24.0
  positive_overlap: 0.1
  positive_radius: 0.05      # GT point matches
  fine_pairs: 64             # GT superpoint pairs per sample for the fine loss
  cross_modal_weight: 0.5    # lambda
  temperature: 0.1
train:
  learning_rate: 0.0005     # warm-started from the 4-stage model (train.py --init)
  weight_decay: 0.000001
  lr_decay: 0.95             # per 1000 steps
  steps: 100000
  validate_every: 500
  checkpoint_every: 250
  probe_rotation_deg: 60.0  # held-in pairs are also validated with the source turned by this much (training/probe.py)
  threads: 2
  seed: 1
