# Fig. 5 (unperceived rough terrain): a smooth random surface whose max - min height is 10%
# of the leg length (hip pitch axis to sole, straight leg: 0.374 + 0.422 + 0.081 = 0.877 m
# -> 0.088 m),
# v_ref = 0.2 m/s. Paper: "The maximum tolerable roughness ... is 10% of the robot's leg length".
name: terrain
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
    kind: rough
    amplitude: 0.088
    wavelength: 2.0
    seed: 0
controller:
  v_ref: [0.2, 0.0]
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
