# Regression floors. Raised on 2026-12-13 to the numbers of the second
# perception stack, on 2026-12-19 for the ground tolerance below the plane,
# and on 2026-12-19 again when the run grew from 3 to 30 frames per seed
# (trunk tracking and the side bands only show as the vehicle closes in) and
# gained the trunk-object scores, and on 2026-12-20 for trunk labelling
# (edges that spread with the width, the columns up to a nearer surface and
# within half a block of an edge), and later that day for trunk tracking
# (carried strips trimmed to the trunk, open candidates' closed edges, 12
# carried frames). Output is deterministic: the margins (0.03
# below on rates to beat, 0.01-0.02 above on rates to stay under, 0.05 on
# object recall) leave room for deliberate trade-offs only. Rates are
# fractions.
# Each entry: class:within_index:key:min|max:threshold, within index
# 0 = 7 m, 1 = 8 m, 2 = 10 m; class "trunks" reads the trunk objects within
# 7 m (its within index is ignored). Raise the floors as the stack improves.
set(CANOPY_REGRESSION_SEEDS 1 2)
set(CANOPY_REGRESSION_FRAMES 30)
set(CANOPY_WITHIN_M 7 8 10)

# Checks every preset shares: trunk objects (acceptance bound on diameter).
set(CANOPY_TRUNK_OBJECT_FLOORS "trunks:0:median_diameter_rel_error:max:0.15")

# measured: ground@10 tpr 0.987 fpr 0.002, trunk@7 tpr 0.988 fpr 0.004,
# trunks recall 1.000 false/frame 0.000 diameter error 0.076
set(CANOPY_FLOORS_simple
    "ground:2:tpr:min:0.95" "ground:2:fpr:max:0.02" "trunk:0:tpr:min:0.95" "trunk:0:fpr:max:0.02"
    "water:0:fpr:max:0.01" "trunks:0:recall:min:0.95" "trunks:0:false_trunks_per_frame:max:0.05"
    ${CANOPY_TRUNK_OBJECT_FLOORS})
# measured: ground@10 tpr 0.956 fpr 0.025, trunk@7 tpr 0.962 fpr 0.004,
# trunks recall 1.000 false/frame 0.000 diameter error 0.067
set(CANOPY_FLOORS_moderate
    "ground:2:tpr:min:0.92" "ground:2:fpr:max:0.04" "trunk:0:tpr:min:0.93" "trunk:0:fpr:max:0.02"
    "water:0:fpr:max:0.01" "trunks:0:recall:min:0.95" "trunks:0:false_trunks_per_frame:max:0.05"
    ${CANOPY_TRUNK_OBJECT_FLOORS})
# measured: ground@10 tpr 0.960 fpr 0.014, trunk@7 tpr 0.968 fpr 0.005,
# trunks recall 0.899 false/frame 0.000 diameter error 0.071
set(CANOPY_FLOORS_complex
    "ground:2:tpr:min:0.93" "ground:2:fpr:max:0.03" "trunk:0:tpr:min:0.93" "trunk:0:fpr:max:0.02"
    "water:0:fpr:max:0.01" "trunks:0:recall:min:0.85" "trunks:0:false_trunks_per_frame:max:0.05"
    ${CANOPY_TRUNK_OBJECT_FLOORS})
# measured: ground@10 tpr 0.956 fpr 0.014, trunk@7 tpr 0.995 fpr 0.002,
# water@7 tpr 0.971 fpr 0.009, trunks recall 1.000 false/frame 0.000 diameter error 0.049
set(CANOPY_FLOORS_standing-water
    "ground:2:tpr:min:0.92" "ground:2:fpr:max:0.03" "trunk:0:tpr:min:0.96" "water:0:tpr:min:0.94"
    "water:0:fpr:max:0.02" "trunks:0:recall:min:0.95" "trunks:0:false_trunks_per_frame:max:0.05"
    ${CANOPY_TRUNK_OBJECT_FLOORS})
# measured: ground@10 tpr 0.969 fpr 0.017, trunk@7 tpr 0.960,
# water@7 tpr 0.969 fpr 0.007, trunks recall 1.000 false/frame 0.000 diameter error 0.067
set(CANOPY_FLOORS_running-water
    "ground:2:tpr:min:0.94" "ground:2:fpr:max:0.03" "trunk:0:tpr:min:0.93" "water:0:tpr:min:0.94"
    "water:0:fpr:max:0.02" "trunks:0:recall:min:0.95" "trunks:0:false_trunks_per_frame:max:0.05"
    ${CANOPY_TRUNK_OBJECT_FLOORS})
# measured: ground@10 tpr 0.981 fpr 0.012, trunk@7 tpr 0.975 fpr 0.010,
# trunks recall 1.000 false/frame 0.017 diameter error 0.071
set(CANOPY_FLOORS_backlit
    "ground:2:tpr:min:0.95" "ground:2:fpr:max:0.02" "trunk:0:tpr:min:0.94" "trunk:0:fpr:max:0.02"
    "water:0:fpr:max:0.01" "trunks:0:recall:min:0.95" "trunks:0:false_trunks_per_frame:max:0.08"
    ${CANOPY_TRUNK_OBJECT_FLOORS})
