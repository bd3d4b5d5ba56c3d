# The tolerance suite as issue #13 found it (experiments/tolerance.yaml from 963434e,
# 2026-12-12, to 2026-12-17): its 16 rows, one seed per value. The rows are those of today's suite
# without the eight walking pushes of issue #15, so its wall time compares with the issue's
# "20 min with one seed per value" (docs/performance.md, "The suite as issue #13 found it"):
#   walkctl sweep docs/results/tolerance-16-rows.yaml --jobs 2
name: tolerance-16-rows
experiment: experiments/stepping.yaml
seeds: 1
set: {duration: 30.0}
rows:
  # Table I: maximum tolerable noise (zero-mean Gaussian, std sigma)
  - {name: "position noise [deg]", param: perturbations.noise.position_deg, low: 0, high: 8, tolerance: 0.2, paper: 1.8}
  - {name: "velocity noise [deg/s]", param: perturbations.noise.velocity_deg_s, low: 0, high: 60, tolerance: 1, paper: 9.9}
  - {name: "torque noise [N m]", param: perturbations.noise.torque_nm, low: 0, high: 40, tolerance: 1, paper: 3}
  # Table II: maximum mass added to links in the simulator only (model error)
  - {name: "pelvis mass [kg]", param: robot.added_mass.pelvis, low: 0, high: 40, tolerance: 1, paper: 3}
  - {name: "left thigh mass [kg]", param: robot.added_mass.l_uleg, low: 0, high: 40, tolerance: 1, paper: 5}
  - {name: "left foot mass [kg]", param: robot.added_mass.l_foot, low: 0, high: 20, tolerance: 0.5, paper: 3}
  - name: "both feet mass [kg each]"
    param: [robot.added_mass.l_foot, robot.added_mass.r_foot]
    low: 0
    high: 20
    tolerance: 0.5
    paper: 3
  # Sec. IV-D: left thigh longer and left shank shorter by the same amount
  - name: "left thigh +L, shank -L [m]"
    param: {robot.link_length.l_uleg: 1, robot.link_length.l_lleg: -1}
    low: 0
    high: 0.2
    tolerance: 0.005
    paper: 0.10
  # Sec. IV-B: total sensing + actuation delay while stepping in place
  - {name: "delay [s]", experiment: experiments/delay.yaml, param: perturbations.delay, low: 0, high: 0.05, tolerance: 0.001, paper: 0.0107}
  # Fig. 2: constant push on the pelvis while standing (4 s hold, then 2 s), per direction
  - name: "static push front [N]"
    experiment: experiments/stand_push.yaml
    set: {duration: 7.0, perturbations.pushes: [{start: 1.0, duration: 4.0, force: [0.0, 0.0, 0.0], link: pelvis}]}
    param: perturbations.pushes.0.force.0
    low: 0
    high: 600
    tolerance: 5
    paper: 50
  - name: "static push back [N]"
    experiment: experiments/stand_push.yaml
    set: {duration: 7.0, perturbations.pushes: [{start: 1.0, duration: 4.0, force: [0.0, 0.0, 0.0], link: pelvis}]}
    param: {perturbations.pushes.0.force.0: -1}
    low: 0
    high: 600
    tolerance: 5
    paper: 50
  - name: "static push left [N]"
    experiment: experiments/stand_push.yaml
    set: {duration: 7.0, perturbations.pushes: [{start: 1.0, duration: 4.0, force: [0.0, 0.0, 0.0], link: pelvis}]}
    param: perturbations.pushes.0.force.1
    low: 0
    high: 600
    tolerance: 5
    paper: 50
  - name: "static push right [N]"
    experiment: experiments/stand_push.yaml
    set: {duration: 7.0, perturbations.pushes: [{start: 1.0, duration: 4.0, force: [0.0, 0.0, 0.0], link: pelvis}]}
    param: {perturbations.pushes.0.force.1: -1}
    low: 0
    high: 600
    tolerance: 5
    paper: 50
  # Fig. 4: a 0.5 s push to the left on the pelvis at t = 30 s, walking at 0.4 m/s
  - name: "walking push left [N]"
    experiment: experiments/push.yaml
    set: {duration: 40.0, perturbations.pushes: [{start: 30.0, duration: 0.5, force: [0.0, 40.0, 0.0], link: pelvis}]}
    param: perturbations.pushes.0.force.1
    low: 0
    high: 400
    tolerance: 5
    paper: 40
  # Fig. 5: smooth rough terrain, max - min height (paper: 10% of the leg length), 0.2 m/s
  - name: "terrain roughness [m]"
    experiment: experiments/terrain.yaml
    set: {duration: 60.0}
    param: world.terrain.amplitude
    low: 0
    high: 0.4
    tolerance: 0.005
    paper: 0.088
  # Fig. 6: incline growing 0.02 rad every 3 m up to max, position feedback, 0.3 m/s
  - name: "slope [rad]"
    experiment: experiments/slope.yaml
    set: {duration: 110.0}
    param: world.terrain.max
    low: 0.02
    high: 0.16
    tolerance: 0.004
    paper: 0.0803
