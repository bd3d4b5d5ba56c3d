# The suite's eight walking-push rows (0.5 s and 0.1 s) at steps 12, 14, 16 and 18 instead of
# 10 (the same swing foot, phase 0.7; each run 5.4 s past the push's start, as the rows' 12 s):
# the same pushes in other states of the walk (docs/results.md, "Ten onsets and four other
# steps").
name: walking-push-rows-steps12to18
experiment: ../../experiments/walk.yaml
seeds: 1
rows:
- name: walking push 0.5 s forward step 12 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 13.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 12
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s forward step 14 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 14.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 14
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s forward step 16 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 15.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 16
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s forward step 18 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 16.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 18
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left step 12 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 13.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 12
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left step 14 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 14.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 14
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left step 16 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 15.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 16
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s left step 18 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 16.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 18
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward step 12 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 13.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 12
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward step 14 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 14.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 14
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward step 16 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 15.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 16
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s backward step 18 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 16.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 18
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right step 12 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 13.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 12
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right step 14 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 14.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 14
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right step 16 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 15.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 16
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.5 s right step 18 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 16.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 18
      phase: 0.7
      duration: 0.5
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 400
  tolerance: 5
  paper: 40
- name: walking push 0.1 s forward step 12 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 13.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 12
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s forward step 14 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 14.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 14
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s forward step 16 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 15.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 16
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s forward step 18 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 16.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 18
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 0.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s left step 12 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 13.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 12
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s left step 14 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 14.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 14
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s left step 16 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 15.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 16
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s left step 18 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 16.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 18
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 90.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s backward step 12 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 13.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 12
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s backward step 14 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 14.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 14
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s backward step 16 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 15.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 16
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s backward step 18 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 16.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 18
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 180.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s right step 12 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 13.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 12
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s right step 14 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 14.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 14
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s right step 16 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 15.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 16
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
- name: walking push 0.1 s right step 18 [N]
  experiment: ../../experiments/walk.yaml
  set:
    duration: 16.0
    controller.v_ref:
    - 0.4
    - 0.0
    perturbations.pushes:
    - at_step: 18
      phase: 0.7
      duration: 0.1
      magnitude: 0.0
      direction_deg: 270.0
      link: pelvis
  param: perturbations.pushes.0.magnitude
  low: 0
  high: 2500
  tolerance: 25
  paper: 200
