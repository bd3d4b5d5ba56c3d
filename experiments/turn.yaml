# Turning with a command schedule (beyond the paper, which walks straight only): a figure of
# eight at 0.3 m/s, a left circle at +0.3 rad/s (radius ~1 m, 21 s) then a right one at
# -0.3 rad/s, then stepping in place. v_ref is in the robot's heading frame; each change is
# ramped (gains.walk.v_ref_rate, gains.walk.yaw_rate_rate). Try another schedule with e.g.
#   walkctl run experiments/turn.yaml --set 'controller.commands=[{at: 0, v_ref: [0, 0], yaw_rate: 0.5}]'
name: turn
duration: 50.0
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
  yaw_rate: 0.0
  commands:
    - {at: 0.0, v_ref: [0.3, 0.0], yaw_rate: 0.3}
    - {at: 23.0, yaw_rate: -0.3}
    - {at: 44.0, v_ref: [0.0, 0.0], yaw_rate: 0.0}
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
