name: tolerance-bracket-check
experiment: experiments/stepping.yaml
seeds: 3
set:
  duration: 30.0
rows:
- name: position noise [deg]
  param: perturbations.noise.position_deg
  low: 5.625
  high: 5.75
  tolerance: 0.12625
  paper: 1.8
- name: velocity noise [deg/s]
  param: perturbations.noise.velocity_deg_s
  low: 13.125
  high: 14.0625
  tolerance: 0.946875
  paper: 9.9
- name: torque noise [N m]
  param: perturbations.noise.torque_nm
  low: 7.5
  high: 8.125
  tolerance: 0.63125
  paper: 3
- name: pelvis mass [kg]
  param: robot.added_mass.pelvis
  low: 39.0
  high: 40.0
  tolerance: 1.01
  paper: 3
- name: left thigh mass [kg]
  param: robot.added_mass.l_uleg
  low: 39.0
  high: 40.0
  tolerance: 1.01
  paper: 5
- name: left foot mass [kg]
  param: robot.added_mass.l_foot
  low: 19.5
  high: 20.0
  tolerance: 0.505
  paper: 3
- name: both feet mass [kg each]
  param:
  - robot.added_mass.l_foot
  - robot.added_mass.r_foot
  low: 19.5
  high: 20.0
  tolerance: 0.505
  paper: 3
- name: left thigh +L, shank -L [m]
  param:
    robot.link_length.l_uleg: 1
    robot.link_length.l_lleg: -1
  low: 0.1125
  high: 0.115625
  tolerance: 0.003156250000000003
  paper: 0.1
- name: delay [s]
  experiment: experiments/delay.yaml
  param: perturbations.delay
  low: 0.0125
  high: 0.013281250000000001
  tolerance: 0.0007890625000000007
  paper: 0.0107
- name: static push front [N]
  experiment: experiments/stand_push.yaml
  set:
    duration: 7.0
    perturbations.pushes:
    - start: 1.0
      duration: 4.0
      force:
      - 0.0
      - 0.0
      - 0.0
      link: pelvis
  param: perturbations.pushes.0.force.0
  low: 150.0
  high: 154.6875
  tolerance: 4.734375
  paper: 50
- name: static push back [N]
  experiment: experiments/stand_push.yaml
  set:
    duration: 7.0
    perturbations.pushes:
    - start: 1.0
      duration: 4.0
      force:
      - 0.0
      - 0.0
      - 0.0
      link: pelvis
  param:
    perturbations.pushes.0.force.0: -1
  low: 173.4375
  high: 178.125
  tolerance: 4.734375
  paper: 50
- name: static push left [N]
  experiment: experiments/stand_push.yaml
  set:
    duration: 7.0
    perturbations.pushes:
    - start: 1.0
      duration: 4.0
      force:
      - 0.0
      - 0.0
      - 0.0
      link: pelvis
  param: perturbations.pushes.0.force.1
  low: 182.8125
  high: 187.5
  tolerance: 4.734375
  paper: 50
- name: static push right [N]
  experiment: experiments/stand_push.yaml
  set:
    duration: 7.0
    perturbations.pushes:
    - start: 1.0
      duration: 4.0
      force:
      - 0.0
      - 0.0
      - 0.0
      link: pelvis
  param:
    perturbations.pushes.0.force.1: -1
  low: 173.4375
  high: 178.125
  tolerance: 4.734375
  paper: 50
- name: walking push left [N]
  experiment: experiments/push.yaml
  set:
    duration: 40.0
    perturbations.pushes:
    - start: 30.0
      duration: 0.5
      force:
      - 0.0
      - 40.0
      - 0.0
      link: pelvis
  param: perturbations.pushes.0.force.1
  low: 59.375
  high: 62.5
  tolerance: 3.15625
  paper: 40
- name: walking push 0.5 s forward [N]
  experiment: experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 112.5
  high: 115.625
  tolerance: 3.15625
  paper: 40
- name: walking push 0.5 s left [N]
  experiment: experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 11
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 59.375
  high: 62.5
  tolerance: 3.15625
  paper: 40
- name: walking push 0.5 s backward [N]
  experiment: experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 11
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 193.75
  high: 196.875
  tolerance: 3.15625
  paper: 40
- name: walking push 0.5 s right [N]
  experiment: experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 59.375
  high: 62.5
  tolerance: 3.15625
  paper: 40
- name: walking push 0.1 s forward [N]
  experiment: experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 800.78125
  high: 820.3125
  tolerance: 19.7265625
  paper: 200
- name: walking push 0.1 s left [N]
  experiment: experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 11
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 546.875
  high: 566.40625
  tolerance: 19.7265625
  paper: 200
- name: walking push 0.1 s backward [N]
  experiment: experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 11
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 1582.03125
  high: 1601.5625
  tolerance: 19.7265625
  paper: 200
- name: walking push 0.1 s right [N]
  experiment: experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 390.625
  high: 410.15625
  tolerance: 19.7265625
  paper: 200
- name: terrain roughness [m]
  experiment: experiments/terrain.yaml
  set:
    duration: 60.0
  param: world.terrain.amplitude
  low: 0.184375
  high: 0.1875
  tolerance: 0.003156249999999989
  paper: 0.088
- name: slope [rad]
  experiment: experiments/slope.yaml
  set:
    duration: 110.0
  param: world.terrain.max
  low: 0.156
  high: 0.16
  tolerance: 0.004040000000000004
  paper: 0.0803
