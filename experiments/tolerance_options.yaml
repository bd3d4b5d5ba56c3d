# The suite's rows that stay below twice the paper with the paper's controller
# (experiments/tolerance.yaml), each with the controller option that raises it (none of them
# in the paper, each off by default; docs/controller.md, docs/results.md). The position-noise
# row's option, the settle-phase standing references, is now the default, so that row is gone.
#   walkctl sweep experiments/tolerance_options.yaml --jobs 2
# Same experiments, ranges and 3 seeds per value as the rows of tolerance.yaml they shadow,
# but for the delay rows: 0-0.1 s to 0.002 s (tolerance.yaml: 0-0.05 s to 0.001 s).
name: tolerance_options
experiment: experiments/stepping.yaml
seeds: 3
set: {duration: 30.0}
rows:
  # Table I, velocity noise: rates predicted with the commanded accelerations, averaged over 20 ms
  - name: "velocity noise, predicted rates [deg/s]"
    set: {controller.state_filter.rate_prediction: true, controller.state_filter.velocity_tau: 0.02}
    param: perturbations.noise.velocity_deg_s
    low: 0
    high: 60
    tolerance: 1
    paper: 9.9
  # Sec. IV-B, delay: the controller knows its latency and predicts its state over it
  - name: "delay, latency known [s]"
    experiment: experiments/delay.yaml
    param: {perturbations.delay: 1, controller.state_filter.latency: 1}
    low: 0
    high: 0.1
    tolerance: 0.002
    paper: 0.0107
  # the same, the controller believing 20 ms whatever the delay is
  - name: "delay, latency assumed 20 ms [s]"
    experiment: experiments/delay.yaml
    set: {controller.state_filter.latency: 0.02}
    param: perturbations.delay
    low: 0
    high: 0.1
    tolerance: 0.002
    paper: 0.0107
  # Fig. 4, walking push: step timing adaptation
  - name: "walking push left, step timing [N]"
    experiment: experiments/push.yaml
    set:
      duration: 40.0
      controller.mpc.step_timing.enabled: true
      perturbations.pushes: [{start: 30.0, duration: 0.5, force: [0.0, 40.0, 0.0], link: pelvis}]
    param: perturbations.pushes.0.force.1
    low: 0
    high: 400
    tolerance: 5
    paper: 40
