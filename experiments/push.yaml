# Fig. 4 (push recovery while walking): v_ref = 0.4 m/s, pushes of 40 N lasting 0.5 s on the
# pelvis at t = 30 s to the left, 40 s forward, 50 s to the right, 60 s backward; 70 s in all.
# Paper: "The robot successfully recovers from these pushes and continues stepping forward."
name: push
duration: 70.0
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
  v_ref: [0.4, 0.0]
  step_period: 0.5
  horizon: 5
  foot_separation: 0.25
  com_height: 1.05
  position_feedback: false
  mode: walk
perturbations:
  pushes:
    - {start: 30.0, duration: 0.5, force: [0.0, 40.0, 0.0], link: pelvis}   # left
    - {start: 40.0, duration: 0.5, force: [40.0, 0.0, 0.0], link: pelvis}   # forward
    - {start: 50.0, duration: 0.5, force: [0.0, -40.0, 0.0], link: pelvis}  # right
    - {start: 60.0, duration: 0.5, force: [-40.0, 0.0, 0.0], link: pelvis}  # backward
  noise:
    position_deg: 0.0
    velocity_deg_s: 0.0
    torque_nm: 0.0
  delay: 0.0
output:
  recording: runs/{name}.rrd
