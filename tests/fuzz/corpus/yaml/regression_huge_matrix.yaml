%YAML:1.0
---
image_width: 64
image_height: 48
focal_px: 50.
cx: 32.
cy: 24.
baseline_m: 0.05
K1: !!opencv-matrix
   rows: 100000
   cols: 100000
   dt: d
   data: [ 1. ]
