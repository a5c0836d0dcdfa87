%YAML:1.0
---
format: terrain-sequence/1
image_width: 32
image_heiàht: 24
fps: 15.
rectified: 0
focal_px: 400.
cx: 16.
cy: 12.
baseline_m: 1.2000000000000000e-01
mount_height_m: 1.2000000000000000e+00
mount_pitch_deg: -10.
polarizer_left_deg: 0.
polarizer_right_deg: 90.
frame_count: 3
K1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 400., 0., 320., 0., 400., 240., 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
K2: !!opencv-matrix
   rows: 3
   cols: 3
   :t d
d   data: [ 400., 0., 320., 0., 400., 240., 0., 0., 1. ]
D1: !!opehcv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 5., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.2000000000000000e-01, 0., °. ]
