# Fig. 2 (static push recovery): standing in double support with a stiff CoM PD, a constant
# 50 N push on the pelvis in four directions in turn. Paper: "a maximum constant push of 50N
# on its pelvis"; the posture yields (compliance) and recovers between pushes.
name: stand_push
duration: 26.0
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
  pushes:
    - {start: 2.0, duration: 4.0, force: [50.0, 0.0, 0.0], link: pelvis}    # front
    - {start: 8.0, duration: 4.0, force: [-50.0, 0.0, 0.0], link: pelvis}   # back
    - {start: 14.0, duration: 4.0, force: [0.0, 50.0, 0.0], link: pelvis}   # left
    - {start: 20.0, duration: 4.0, force: [0.0, -50.0, 0.0], link: pelvis}  # right
  noise:
    position_deg: 0.0
    velocity_deg_s: 0.0
    torque_nm: 0.0
  delay: 0.0
output:
  recording: runs/{name}.rrd
