# Standing balance in double support (the low level alone, no perturbation).
# Paper: Sec. IV, "in stance mode we have two PD controllers regulating CoM position and
# torso's posture" - the baseline of Fig. 2. 30 s.
name: stand
duration: 30.0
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
  mode: stand
perturbations:
  pushes: []
  noise:
    position_deg: 0.0
    velocity_deg_s: 0.0
    torque_nm: 0.0
  delay: 0.0
output:
  recording: runs/{name}.rrd
