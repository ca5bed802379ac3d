%YAML:1.0
---
calibration_sd:
   baseline_rel: 1.0000000000000000e-03
   focal_rel: 1.0000000000000000e-03
   principal_point_px: 3.0000000000000004e-01
   vertical_misalignment_px: 1.0000000000000001e-01
   horizontal_misalignment_px: 1.0000000000000001e-01
   residual_distortion_px: 2.0000000000000001e-01
