%YAML:1.0
---/faaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaormat: "terrain-sequence/1"
ig: -10.
polarizer_left_d, 3 ]
