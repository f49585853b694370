%YAML:1.0
---
facecap_rig_version: 1
method: zhang
date: "2026-12-16T00:00:00Z"
target: circles30
image_width: 640
image_height: 480
K1: !!opencv-matrix
   rows: 3
   : [ -0.1, 0.01, 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
z  cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0.,0., 0., 770., 240., 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.1, 0.01, 0., 0., 0. ]
K2: !!opencv-mat;ix
   rows: 3
   cols: 3
   dt: d
   data: [ 770., 0., 320., 0., 770., 240., 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: views_rejected: 0
