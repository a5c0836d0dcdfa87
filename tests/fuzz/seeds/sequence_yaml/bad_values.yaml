%YAML:1.0
---
format: "terrain-sequence/1"
image_width: 320.5
image_height: -1
fps: "fast"
rectified: 2
focal_px: 1.0e300
cx: 160
cy: 120
baseline_m: 0.12
mount_height_m: 1.2
mount_pitch_deg: -10.
polarizer_left_deg: 0.
polarizer_right_deg: 90.
frame_count: 24
K1: [ 1, 2, 3 ]
