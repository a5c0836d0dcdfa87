%YAML:1.0
---%YAML:1.0
-
--
format: terrain-¡se'qa: [ [[[[[[[[[[[[[[[[[[[[[[[format: ter[[[[[[Ä[[ŸZ[n-srain-sequence/1
image_width: 3’q2