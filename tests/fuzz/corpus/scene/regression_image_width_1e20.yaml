%YAML:1.0
---
# The paper's set-up (Sec. V): four AprilTags (tag36h11) inside the unit circle around (0, 0),
# the camera 1.5 m west of the cluster centre facing east. Tags stand at camera height and face
# the camera's start position (no yaw given). Sizes are the printed size including the white
# border.
name: default
family: tag36h11
camera_height_m: 0.5
ground_seed: 1
background_gray: 0.55
tag_size_m: 0.2
start: { x: -1.5, y: 0.0, theta: 0.0 }
# The paper's rig: 1024 x 768, 70 deg horizontal field of view, 5 cm baseline.
rig:
  image_width: 1e20
  image_height: 768
  focal_px: 731.2118
  cx: 512.0
  cy: 384.0
  baseline_m: 0.05
tags:
  - { id: 0, x: -0.45, y: 0.35 }
  - { id: 1, x: 0.20, y: -0.55 }
  - { id: 2, x: 0.60, y: 0.10 }
  - { id: 3, x: -0.10, y: -0.15 }
