# Sec. IV-B (delayed communication): in-place stepping with a total sensing + actuation delay
# of 10.7 ms, the largest the paper's controller tolerated ("a total delay of about 10.7ms").
name: delay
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
    position_deg: 0.0
    velocity_deg_s: 0.0
    torque_nm: 0.0
  delay: 0.0107
output:
  recording: runs/{name}.rrd
