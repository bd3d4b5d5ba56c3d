# The suite's three 0.5 s sideways and backward walking-push rows with the push 3-9 ms later
# (phase + 0.002 k of a 0.5 s step, k = 3..9): with walking-push-rows-shift{1,2}ms.yaml and the
# suite's own row, ten onsets of the same push (docs/results.md, "Ten onsets and four
# other steps").
name: walking-push-rows-shift3to9ms
experiment: ../../experiments/walk.yaml
seeds: 1
rows:
- name: walking push 0.5 s right +3 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.706
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right +4 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.708
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right +5 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.71
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right +6 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.712
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right +7 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.714
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right +8 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.716
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right +9 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.718
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left +3 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.706
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left +4 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.708
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left +5 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.71
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left +6 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.712
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left +7 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.714
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left +8 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.716
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left +9 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.718
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward +3 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.706
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward +4 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.708
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward +5 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.71
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward +6 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.712
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward +7 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.714
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward +8 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.716
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward +9 ms [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 12.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 10
      phase: 0.718
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
