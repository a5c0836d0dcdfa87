%YAML:1.0
- format: "terrain-sequence/1"
  image_width: 32
