# Walking at a commanded average velocity (Sec. IV: "controllability over forward speed,
# namely from -0.2m/s up to 0.5m/s"; 150 s runs). Change the speed with
#   walkctl run experiments/walk.yaml --set controller.v_ref=[0.4,0]
name: walk
duration: 150.0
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
  v_ref: [0.3, 0.0]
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
