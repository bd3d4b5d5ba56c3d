# Table II (model errors, simulator only; the controller's model is untouched), during
# in-place stepping. Paper: pelvis +3 kg (a), left thigh +5 kg (b), left foot +3 kg (c), both
# feet +3 kg each (d); and left thigh 10 cm longer with left shank 10 cm shorter. This file is
# row (a); the others are variants:
#   --set robot.added_mass={}  --set robot.added_mass.l_uleg=5                      # (b)
#   --set robot.added_mass={}  --set robot.added_mass.l_foot=3                      # (c)
#   --set robot.added_mass={l_foot: 3, r_foot: 3}                                   # (d)
#   --set robot.added_mass={}  --set robot.link_length={l_uleg: 0.1, l_lleg: -0.1}  # lengths
name: model_error
duration: 60.0
seed: 0
robot:
  model: atlas_v3
  added_mass: {pelvis: 3.0}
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
  delay: 0.0
output:
  recording: runs/{name}.rrd
