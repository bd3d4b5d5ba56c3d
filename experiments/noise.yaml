# Table I (maximum tolerable noise), during in-place stepping. Paper: position sensors & IMU
# sigma = 1.8 deg; velocity sensors & IMU 9.9 deg/s; output torques 3 N m. Each row was found
# with the other two at zero. This file is the first row; the other two are variants:
#   walkctl run experiments/noise.yaml --set perturbations.noise.position_deg=0 --set perturbations.noise.velocity_deg_s=9.9
#   walkctl run experiments/noise.yaml --set perturbations.noise.position_deg=0 --set perturbations.noise.torque_nm=3
name: noise
duration: 60.0
seed: 0
robot:
  model: atlas_v3
  added_mass: {}
  link_length: {}
world:
  timestep: 0.001
  friction: 1.0
  terrain:
    kind: flat
controller:
  v_ref: [0.0, 0.0]
  step_period: 0.5
  horizon: 5
  foot_separation: 0.25
  com_height: 1.05
  position_feedback: false
  mode: walk
perturbations:
  pushes: []
  noise:
    position_deg: 1.8
    velocity_deg_s: 0.0
    torque_nm: 0.0
  delay: 0.0
output:
  recording: runs/{name}.rrd
