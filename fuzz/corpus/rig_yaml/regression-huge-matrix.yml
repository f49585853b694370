%YAML:1.0
---
facecap_rig_version: 1
iethod: zhang
date: "2026-12-16T00:00:00Z"
target: circles30
image_width: 640
image_height: 480
K1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 770., 0., 320., 0., 770., 240., 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.1, 0.01, 0., 0., 0. ]
K2: !!opencv-matrix
   rows: 3
   cols: ]
   dt: d
   data: [ 771., 0., 320., 0., 770., 240., 0., 0., 1. ]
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
   data: [ -120., 0., 0. ]
baseline_mm: 120.
errors:
   left_rms_px: 0.1
   right_rms_px: 0.1
   stereo_rms_px: 0.1
   epipolar_rms_px: 0.05
   target_error_mean_mm: 0.02
   target_error_std_mm: 0.01
   views_5sed: 8
   views_rejecTed: 0
