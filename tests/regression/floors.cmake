# Regression floors, raised on 2026-12-13 to the numbers of the second
# perception stack (ground fill and profile, trunk detector, water stage; BM
# matcher), and on 2026-12-19 for the ground tolerance below the plane (trunk
# tracking needs more than 3 frames to show), minus a margin of 0.05 on rates to beat and plus 0.02 on rates to
# stay under. Rates are fractions.
# Each entry: class:within_index:key:min|max:threshold, within index
# 0 = 7 m, 1 = 8 m, 2 = 10 m. Raise the floors as the stack improves.
set(CANOPY_REGRESSION_SEEDS 1 2)
set(CANOPY_REGRESSION_FRAMES 3)
set(CANOPY_WITHIN_M 7 8 10)

# measured: ground@10 tpr 0.993 fpr 0.000, trunk@7 tpr 0.947 fpr 0.003
set(CANOPY_FLOORS_simple
    "ground:2:tpr:min:0.94" "ground:2:fpr:max:0.02" "trunk:0:tpr:min:0.89" "trunk:0:fpr:max:0.02"
    "water:0:fpr:max:0.01")
# measured: ground@10 tpr 0.971 fpr 0.022, trunk@7 tpr 0.894 fpr 0.011
set(CANOPY_FLOORS_moderate
    "ground:2:tpr:min:0.92" "ground:2:fpr:max:0.04" "trunk:0:tpr:min:0.84" "trunk:0:fpr:max:0.03"
    "water:0:fpr:max:0.01")
# measured: ground@10 tpr 0.988 fpr 0.012, trunk@7 tpr 0.923 fpr 0.001
set(CANOPY_FLOORS_complex
    "ground:2:tpr:min:0.93" "ground:2:fpr:max:0.04" "trunk:0:tpr:min:0.88" "trunk:0:fpr:max:0.02"
    "water:0:fpr:max:0.01")
# measured: ground@10 tpr 0.980 fpr 0.024, trunk@7 tpr 0.961, water@7 tpr 0.957 fpr 0.002
set(CANOPY_FLOORS_standing-water
    "ground:2:tpr:min:0.93" "ground:2:fpr:max:0.05" "trunk:0:tpr:min:0.92" "water:0:tpr:min:0.90"
    "water:0:fpr:max:0.02")
# measured: ground@10 tpr 0.981 fpr 0.021, trunk@7 tpr 0.881, water@7 tpr 0.948 fpr 0.003
set(CANOPY_FLOORS_running-water
    "ground:2:tpr:min:0.93" "ground:2:fpr:max:0.04" "trunk:0:tpr:min:0.83" "water:0:tpr:min:0.90"
    "water:0:fpr:max:0.02")
# measured: ground@10 tpr 0.987 fpr 0.013, trunk@7 tpr 0.935 fpr 0.013
set(CANOPY_FLOORS_backlit
    "ground:2:tpr:min:0.93" "ground:2:fpr:max:0.04" "trunk:0:tpr:min:0.89" "trunk:0:fpr:max:0.03"
    "water:0:fpr:max:0.01")
