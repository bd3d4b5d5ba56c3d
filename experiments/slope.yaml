# Fig. 6 (slopes): flat for 2 m, then the incline grows by 0.02 rad every 3 m up to 4.6 deg
# (0.0803 rad), with position feedback x(t) = v_ref t. Paper: "It can go maximally on the
# slope of 4.6 deg".
name: slope
duration: 90.0
seed: 0
robot:
  model: atlas_v3
  added_mass: {}
  link_length: {}
world:
  timestep: 0.001
  friction: 1.0
  terrain:
    kind: slope
    start: 2.0
    increment: 0.02
    every: 3.0
    max: 0.0803
controller:
  v_ref: [0.3, 0.0]
  step_period: 0.5
  horizon: 5
  foot_separation: 0.25
  com_height: 1.05
  position_feedback: true
  mode: walk
perturbations:
  pushes: []
  noise:
    position_deg: 0.0
    velocity_deg_s: 0.0
    torque_nm: 0.0
  delay: 0.0
output:
  recording: runs/{name}.rrd
