%YAML:1.0
---
format: terrain-sequence/1
image_width: 1.0e30
image_height: 24
fps: 15.
rectified: 1
focal_px: 400.
cx: 16.
cy: 12.
baseline_m: 1.2000000000000000e-01
mount_height_m: 1.2000000000000000e+00
mount_pitch_deg: -10.
polarizer_left_deg: 0.
polarizer_right_deg: 90.
frame_count: 3
