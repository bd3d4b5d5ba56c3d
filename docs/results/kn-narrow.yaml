# The two walking-push rows that fell at the defaults' limit with the wrenches in kN
# (docs/results.md, "The wrenches in kN as the default"), bisected below it:
#   walkctl sweep docs/results/kn-narrow.yaml --set controller.wbc.wrench_unit=1000 --jobs 2
name: kn-narrow
experiment: experiments/stepping.yaml
seeds: 3
set:
  duration: 30.0
rows:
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
  low: 40.625
  high: 59.375
  tolerance: 2.34375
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
  low: 40.625
  high: 59.375
  tolerance: 2.34375
  paper: 40
