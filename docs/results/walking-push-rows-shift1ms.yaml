# The suite's nine walking-push rows (walking-push-rows.yaml) with every push 1 ms later
# (phase + 0.002 of a 0.5 s step; Fig. 4's start + 0.001 s): the same push, a
# probe of how much a limit moves with the trajectory (docs/results.md, 2026-12-24).
name: walking-push-rows-shift1ms
experiment: ../../experiments/stepping.yaml
seeds: 1
set:
  duration: 30.0
rows:
- name: walking push left [N]
  experiment: ../../experiments/push.yaml
  set:
    duration: 40.0
    perturbations.pushes:
    - start: 30.001
      duration: 0.5
      force:
      - 0.0
      - 40.0
      - 0.0
      link: pelvis
  param: perturbations.pushes.0.force.1
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s forward [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.702
      duration: 0.5
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 11
      phase: 0.702
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 11
      phase: 0.702
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.702
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.1 s forward [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.702
      duration: 0.1
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s left [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 11
      phase: 0.702
      duration: 0.1
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s backward [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 11
      phase: 0.702
      duration: 0.1
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s right [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.702
      duration: 0.1
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
