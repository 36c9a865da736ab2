# The shipped evaluation suites, one matrix (agents/bench/suites.py, `suite_matrix`): a suite is a cell
# `<env>-<robot>-<tier>` (plus `-rendered`) of envs x cells below. A cell's keys are those of a suite YAML
# (docs/cli.md): the `cells` rule of its robot-tier, then the env's `override` for that cell; `{env}` (the env's short
# name), `{title}` and, in a rendered cell, `{base}` (its base cell's description) are filled in. A seeded cell
# (no `starts`) has `defaults.episodes` starts; an explicit-start cell as many as its starts file holds.
# Every tier's selection rule: docs/leaderboard.md ("Tiers"), benchmarks/select_hard_starts.py,
# benchmarks/select_occluded_starts.py.

defaults: {seed: 1000, episodes: 50}

cells:
  # the scenario's own starts: the env's samples after reset(seed=seed+i)
  free-easy:
    env_kwargs: {robot: free}
    description: "{title}, free camera, 50 seeded starts from the scenario's initial ranges."
  # planner-selected (seed 001's claim): explicit starts chosen by benchmarks/select_hard_starts.py from the wide
  # scenario <env>-hard (the straight plan with b = 0 leaves the image in 60 %, the optimised plan is certified in
  # all); the paper's set-up is the first start
  free-hard:
    env_kwargs: {robot: free, scenario: "{env}-hard"}
    starts: "starts/{env}-free-hard.json"
    description: "{title}, free camera, 50 planner-selected starts (b = 0 leaves the image in 60 %, all certified)."
  # occluded tier v2 (docs/visibility-planner.md, 'Tier'): one cube between camera and target; 50 explicit starts,
  # each with a certificate (constant-twist waypoints, re-checked on load), selected by
  # benchmarks/select_occluded_starts.py: in every five, three where plain IBVS loses the target behind the cube, two
  # it solves
  free-occluded:
    env_kwargs: {robot: free, scenario: "{env}-occluded"}
    starts: "starts/{env}-free-occluded.json"
    description: "{title}, free camera, a cube between camera and target; 50 certified starts (IBVS occluded on 60 %)."
  # seeded starts of the easy scenario (seeds 1000.., for every env) under the sim-to-real gaps of vs_gym.wrappers,
  # each drawn per episode from the episode's seed: calibration error (fx, fy, cx, cy each off by up to 3 %, the controller's model of the camera),
  # one step of action latency, 0.5 px feature noise and 2 % detection dropout (a lost block keeps its last value);
  # the success test is the env's own (true pose and true features)
  free-robust:
    env_kwargs: {robot: free}
    tier: robust
    env_wrapper:
      - vs_gym.wrappers.CalibrationError: {rel_error: 0.03}
      - vs_gym.wrappers.ActionLatency: {steps: 1}
      - vs_gym.wrappers.FeatureNoise: {sigma_px: 0.5}
      - vs_gym.wrappers.DetectionDropout: {p: 0.02}
    description: "{title}, free camera, the easy starts under 3 % calibration error, 1 step of latency, 0.5 px noise and 2 % dropout."
  # unselected: the first 50 seeded starts of the wide scenario <env>-hard, the candidate distribution the hard tier
  # selects from, with no selection at all: the numbers beside the hard tier's that no selection rule shaped
  free-wide:
    env_kwargs: {robot: free, scenario: "{env}-hard"}
    tier: wide
    description: "{title}, free camera, 50 unselected seeded starts of the wide scenario {env}-hard."
  # the eye-in-hand Panda: the scenario's own starts, reachable by the arm (IK, joint limits) without collision; the
  # table, the target and the obstacles are collision bodies
  panda-easy:
    env_kwargs: {robot: panda}
    description: "{title}, Panda arm, 50 seeded reachable starts from the scenario's initial ranges."
  # starts chosen by benchmarks/select_hard_starts.py --robot panda from the wide scenario among those the arm reaches
  panda-hard:
    env_kwargs: {robot: panda, scenario: "{env}-hard"}
    starts: "starts/{env}-panda-hard.json"
    description: "{title}, Panda arm, 50 planner-selected reachable starts."
  # the cube of <env>-occluded is a collision body for the arm and the camera; seeded, no certificate
  panda-occluded:
    env_kwargs: {robot: panda, scenario: "{env}-occluded"}
    description: "{title}, Panda arm, 50 seeded reachable starts with a cube between camera and target (uncertified, no certificate covers the arm)."

# `<cell>-rendered`: the base cell's starts (same seeds or file) with features measured from the rendered image
rendered:
  env_kwargs: {feature_source: rendered}
  description: "{base} Features measured from the rendered image (feature_source=rendered)."

envs:
  pointsface:
    env_id: vs_gym/PointsFace-v2
    title: PointsFace
    suites: [free-easy, free-easy-rendered, free-hard, free-hard-rendered, free-occluded, free-robust, panda-easy,
             panda-hard, panda-occluded]
    override:
      # seed 000's claim: starts anywhere in V' with any rotation (scenario pointsface-hard), seeded
      free-hard:
        starts: null
        description: "PointsFace, free camera, 50 seeded starts anywhere in V' (depth 0.2-0.45 m, any rotation)."
      panda-hard:
        starts: null
        description: "PointsFace, Panda arm, 50 seeded reachable starts anywhere in V' (depth 0.2-0.45 m, any rotation)."
  circlepoint:
    env_id: vs_gym/CirclePoint-v2
    title: CirclePoint
    suites: [free-easy, free-easy-rendered, free-hard, free-hard-rendered, free-occluded, free-robust, free-wide,
             panda-easy, panda-hard, panda-occluded]
    override:
      free-easy: {seed: 2000}
  threespheres:
    env_id: vs_gym/ThreeSpheres-v2
    title: ThreeSpheres
    suites: [free-easy, free-easy-rendered, free-hard, free-hard-rendered, free-occluded, free-robust, free-wide,
             panda-easy, panda-hard, panda-occluded]
    override:
      free-easy: {seed: 3000}
