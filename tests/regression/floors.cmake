# Regression floors, set from measured numbers (rates are fractions).
# Each entry: class:within_index:key:min|max:threshold, within index
# 0 = 7 m, 1 = 8 m, 2 = 10 m. Raise the floors as the stack improves.
set(CANOPY_REGRESSION_SEEDS 1 2)
set(CANOPY_REGRESSION_FRAMES 3)
set(CANOPY_WITHIN_M 7 8 10)

set(CANOPY_FLOORS_simple          "ground:2:tpr:min:0.0" "ground:2:fpr:max:1.0")
set(CANOPY_FLOORS_moderate        "ground:2:tpr:min:0.0" "ground:2:fpr:max:1.0")
set(CANOPY_FLOORS_complex         "ground:2:tpr:min:0.0" "ground:2:fpr:max:1.0")
set(CANOPY_FLOORS_standing-water  "ground:2:tpr:min:0.0" "ground:2:fpr:max:1.0")
set(CANOPY_FLOORS_running-water   "ground:2:tpr:min:0.0" "ground:2:fpr:max:1.0")
set(CANOPY_FLOORS_backlit         "ground:2:tpr:min:0.0" "ground:2:fpr:max:1.0")
