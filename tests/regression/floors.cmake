# Regression floors. Since 2026-12-22 the trunk objects' truth is the
# sequence's scene.json (canopy-eval scores exact trunk axes and diameter_m when
# present); measured then with it: diameter error simple 0.102, moderate
# 0.088, complex 0.101, standing-water 0.044, running-water 0.072, backlit
# 0.107 (ceiling 0.15 kept); trunk recall 1.000 except complex (below).
# Raised on 2026-12-13 to the numbers of the second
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
# trunks recall 0.899 false/frame 0.000 diameter error 0.071. On 2026-12-22
# the truth trunks became scene.json's (exact axes, diameter_m): two trunks side
# by side at one depth, one label blob before, are two objects now, and the
# stack reports them as one (e.g. seed 1 frames 15-30, columns 115-227):
# recall 0.800, diameter error 0.101, so the recall floor is 0.75.
set(CANOPY_FLOORS_complex
    "ground:2:tpr:min:0.93" "ground:2:fpr:max:0.03" "trunk:0:tpr:min:0.93" "trunk:0:fpr:max:0.02"
    "water:0:fpr:max:0.01" "trunks:0:recall:min:0.75" "trunks:0:false_trunks_per_frame:max:0.05"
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

# The random world (canopy-sim --preset random): CANOPY_RANDOM_SEED_COUNT
# seeds drawn at run time x CANOPY_RANDOM_FRAMES frames, pooled. Floors set on
# 2026-12-22 from 60 seeds drawn then (run_acceptance.sh --random 60, 30
# frames each, the world with ditches, logs and leaning trunks), over every
# triple of them (34220): well below the worst triple, because 10 frames
# spread much wider than 30 (a first draw of 10 frames had ground labelled
# hazard at 0.345 where the worst 30-frame triple had 0.292). A pooled rate
# lies between its sequences' rates, so a draw fails only if its scenes are
# far worse than all 60 were, or the stack collapses. The stack is not built for this world yet (issue 21) and a single
# scene can fail it outright, so the floors are low: they catch a collapse,
# not a small loss; raise them as the stack improves. Obstacle object recall
# is not floored: a draw of 3 often has no obstacle >= 0.3 m within 5 m
# (undefined figures are noted, not failed).
set(CANOPY_RANDOM_SEED_COUNT 3)
set(CANOPY_RANDOM_FRAMES 10)
set(CANOPY_OBJECT_WITHIN_M 5 7)
# measured over the triples (worst / 0.1st percentile from the bad end / median):
# ground@10 tpr 0.336/0.401/0.834 fpr 0.274/0.245/0.055, trunk@7 tpr
# 0.048/0.180/0.783 fpr 0.091/0.075/0.017, water@7 tpr 0.918/0.918/0.970 fpr
# 0.067/0.060/0.005, hazard recall@7 0.066/0.163/0.620, ground as hazard@10
# 0.292/0.252/0.035, trunks recall 0.136/0.215/0.616, false/frame
# 0.956/0.733/0.122
set(CANOPY_FLOORS_random
    "ground:2:tpr:min:0.20" "ground:2:fpr:max:0.40" "trunk:0:tpr:min:0.02" "trunk:0:fpr:max:0.18"
    "water:0:tpr:min:0.80" "water:0:fpr:max:0.12" "confusion:0:hazard_recall:min:0.03"
    "confusion:2:ground_as_hazard:max:0.50" "trunks:0:recall:min:0.05"
    "trunks:0:false_trunks_per_frame:max:1.50")
