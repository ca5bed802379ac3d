%YAML:1.0
---
image_width: 640
image_height: 480
focal_px: 5.3e+02
cx: 320.5
cy: 240.5
baseline_m: 6.0e-02
K1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data:[ 530., 0., 320., 0., 530., 240., 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data:[ -0.1, 0.01, 0., 0., 0. ]
K2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 530., 0., 320., 0., 530., 240., 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.1, 0.01, 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -0.06, 0., 0. ]
rms_px: 0.21
