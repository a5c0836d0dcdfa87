# Regression floors, set from the numbers measured on 2026-12-13 (commit of
# the first perception stack, BM matcher) minus a margin of 0.05 on rates to
# beat and plus 0.03 on rates to stay under. Rates are fractions.
# Each entry: class:within_index:key:min|max:threshold, within index
# 0 = 7 m, 1 = 8 m, 2 = 10 m. Raise the floors as the stack improves.
set(CANOPY_REGRESSION_SEEDS 1 2)
set(CANOPY_REGRESSION_FRAMES 3)
set(CANOPY_WITHIN_M 7 8 10)

# measured: ground@10 tpr 0.724 fpr 0.058, trunk@7 tpr 0.235
set(CANOPY_FLOORS_simple
    "ground:2:tpr:min:0.67" "ground:2:fpr:max:0.09" "trunk:0:tpr:min:0.18" "trunk:0:fpr:max:0.03")
# measured: ground@10 tpr 0.637 fpr 0.063, trunk@7 tpr 0.299
set(CANOPY_FLOORS_moderate
    "ground:2:tpr:min:0.58" "ground:2:fpr:max:0.10" "trunk:0:tpr:min:0.24" "trunk:0:fpr:max:0.03")
# measured: ground@10 tpr 0.640 fpr 0.079, trunk@7 tpr 0.135
set(CANOPY_FLOORS_complex
    "ground:2:tpr:min:0.59" "ground:2:fpr:max:0.11" "trunk:0:tpr:min:0.08" "trunk:0:fpr:max:0.03")
# measured: ground@10 tpr 0.577 fpr 0.040, trunk@7 tpr 0.707, water@7 tpr 0 (no water cues yet)
set(CANOPY_FLOORS_standing-water
    "ground:2:tpr:min:0.52" "ground:2:fpr:max:0.07" "trunk:0:tpr:min:0.65" "water:0:fpr:max:0.03")
# measured: ground@10 tpr 0.631 fpr 0.109, trunk@7 tpr 0.252
set(CANOPY_FLOORS_running-water
    "ground:2:tpr:min:0.58" "ground:2:fpr:max:0.14" "trunk:0:tpr:min:0.20" "water:0:fpr:max:0.03")
# measured: ground@10 tpr 0.661 fpr 0.056, trunk@7 tpr 0.210
set(CANOPY_FLOORS_backlit
    "ground:2:tpr:min:0.61" "ground:2:fpr:max:0.09" "trunk:0:tpr:min:0.16" "trunk:0:fpr:max:0.03")
