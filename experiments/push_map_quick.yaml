# Push-recovery map, walking at 0.4 m/s (issue #15): the largest quick (0.1 s) push on the pelvis,
# by direction in the robot's heading frame (0 forward, 90 left) and by where in the gait it
# begins: single-support phases 10 (right foot swinging) and 11 (left foot swinging), at 0.2
# and 0.7 of each (IHMC's tests push at 0.2, 0.45 and 0.7 of the swing). 8 x 2 x 2 = 32 cells,
# each bisected on the push's magnitude [N]; map.json also gives impulse [N s] and delta-v
# [m/s] = impulse / robot mass. Paper: 40 N x 0.5 s (delta-v 0.135 m/s for 148 kg).
#   walkctl sweep experiments/push_map_quick.yaml --jobs 2   # the paper's mode (fixed step period, the default)
#   walkctl sweep experiments/push_map_quick.yaml --set controller.mpc.step_timing.enabled=true --jobs 2   # the final controller
name: push_map_quick
experiment: walk
set:
  duration: 12.0
  controller.v_ref: [0.4, 0.0]
  perturbations.pushes: [{at_step: 10, phase: 0.2, duration: 0.1, magnitude: 0.0, direction_deg: 0.0, link: pelvis}]
param: perturbations.pushes.0.magnitude
low: 0
high: 2500
tolerance: 25
paper: 40
grid:
  perturbations.pushes.0.direction_deg: [0, 45, 90, 135, 180, 225, 270, 315]
  perturbations.pushes.0.at_step: [10, 11]
  perturbations.pushes.0.phase: [0.2, 0.7]
