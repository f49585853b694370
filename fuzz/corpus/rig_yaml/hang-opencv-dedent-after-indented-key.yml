%YAML:1.0pencv-matrix
   rows: 3
  1 (-.0
-