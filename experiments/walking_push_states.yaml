# The suite's eight walking pushes of 0.5 s and 0.1 s (experiments/tolerance.yaml: 0.4 m/s,
# phase 0.7 of single-support phase 10, right foot swinging, forward and right; of phase 11,
# left foot swinging, left and backward), each met in three states: the suite's step and the
# two following ones of the same swing foot (10 / 12 / 14, or 11 / 13 / 15: the same place in
# the gait, two and four steps later). `per_seed` gives seed k its step, so a value passes only
# if the robot survives the push in all three (docs/sweep.md, "per_seed"). Each run is 14 s, at
# least 4.9 s after the last push's start (the suite's rows: 5.4 s after it, in 12 s).
#   walkctl sweep experiments/walking_push_states.yaml --jobs 2
name: walking-push-states
experiment: experiments/walk.yaml
set:
  duration: 14.0
  controller.v_ref: [0.4, 0.0]
rows:
  - name: "walking push 0.5 s forward, steps 10/12/14 [N]"
    set: {perturbations.pushes: [{at_step: 10, phase: 0.7, duration: 0.5, magnitude: 0.0, direction_deg: 0.0, link: pelvis}]}
    per_seed: &even [{perturbations.pushes.0.at_step: 10}, {perturbations.pushes.0.at_step: 12}, {perturbations.pushes.0.at_step: 14}]
    param: perturbations.pushes.0.magnitude
    low: 0
    high: 400
    tolerance: 5
    paper: 40
  - name: "walking push 0.5 s left, steps 11/13/15 [N]"
    set: {perturbations.pushes: [{at_step: 11, phase: 0.7, duration: 0.5, magnitude: 0.0, direction_deg: 90.0, link: pelvis}]}
    per_seed: &odd [{perturbations.pushes.0.at_step: 11}, {perturbations.pushes.0.at_step: 13}, {perturbations.pushes.0.at_step: 15}]
    param: perturbations.pushes.0.magnitude
    low: 0
    high: 400
    tolerance: 5
    paper: 40
  - name: "walking push 0.5 s backward, steps 11/13/15 [N]"
    set: {perturbations.pushes: [{at_step: 11, phase: 0.7, duration: 0.5, magnitude: 0.0, direction_deg: 180.0, link: pelvis}]}
    per_seed: *odd
    param: perturbations.pushes.0.magnitude
    low: 0
    high: 400
    tolerance: 5
    paper: 40
  - name: "walking push 0.5 s right, steps 10/12/14 [N]"
    set: {perturbations.pushes: [{at_step: 10, phase: 0.7, duration: 0.5, magnitude: 0.0, direction_deg: 270.0, link: pelvis}]}
    per_seed: *even
    param: perturbations.pushes.0.magnitude
    low: 0
    high: 400
    tolerance: 5
    paper: 40
  - name: "walking push 0.1 s forward, steps 10/12/14 [N]"
    set: {perturbations.pushes: [{at_step: 10, phase: 0.7, duration: 0.1, magnitude: 0.0, direction_deg: 0.0, link: pelvis}]}
    per_seed: *even
    param: perturbations.pushes.0.magnitude
    low: 0
    high: 2500
    tolerance: 25
    paper: 200
  - name: "walking push 0.1 s left, steps 11/13/15 [N]"
    set: {perturbations.pushes: [{at_step: 11, phase: 0.7, duration: 0.1, magnitude: 0.0, direction_deg: 90.0, link: pelvis}]}
    per_seed: *odd
    param: perturbations.pushes.0.magnitude
    low: 0
    high: 2500
    tolerance: 25
    paper: 200
  - name: "walking push 0.1 s backward, steps 11/13/15 [N]"
    set: {perturbations.pushes: [{at_step: 11, phase: 0.7, duration: 0.1, magnitude: 0.0, direction_deg: 180.0, link: pelvis}]}
    per_seed: *odd
    param: perturbations.pushes.0.magnitude
    low: 0
    high: 2500
    tolerance: 25
    paper: 200
  - name: "walking push 0.1 s right, steps 10/12/14 [N]"
    set: {perturbations.pushes: [{at_step: 10, phase: 0.7, duration: 0.1, magnitude: 0.0, direction_deg: 270.0, link: pelvis}]}
    per_seed: *even
    param: perturbations.pushes.0.magnitude
    low: 0
    high: 2500
    tolerance: 25
    paper: 200
