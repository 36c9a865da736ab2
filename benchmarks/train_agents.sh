#!/usr/bin/env bash
# Train every shipped agent (the runs behind agents/zoo and benchmarks/results/learning_curves.csv), two at a time:
#   bash benchmarks/train_agents.sh [RUNS_DIR]        (default runs/agents)
# Resumable: a finished run (model.zip) is skipped, an interrupted one (checkpoints/) continues with --resume, so
# rerunning after Ctrl-C, a reboot or a lost session redoes nothing. Then:
#   python3 benchmarks/ship_agents.py RUNS_DIR/*-s[0-9]      (ship the best seed per env/robot/algo, merge the curves)
#   python3 benchmarks/plot_learning_curves.py
# Torch on one thread per run; the free camera uses the native batch (vs-gym train --vec auto), the Panda DummyVecEnv.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-runs/agents}"
mkdir -p "$OUT"
RUN="--no-progress --eval-freq 10000 --eval-episodes 20 --save-freq 20000"
jobs=()
for s in 0 1 2; do
  jobs+=("--algo sac --env vs_gym/PointsFace-v2 --seed $s --out $OUT/pf-sac-s$s")
  jobs+=("--algo sac --env vs_gym/CirclePoint-v2 --seed $s --out $OUT/cp-sac-s$s")
  jobs+=("--algo sac --env vs_gym/ThreeSpheres-v2 --seed $s --out $OUT/ts-sac-s$s")
  jobs+=("--algo ppo --env vs_gym/PointsFace-v2 --seed $s --out $OUT/pf-ppo-s$s")
  jobs+=("--algo td3 --env vs_gym/PointsFace-v2 --seed $s --out $OUT/pf-td3-s$s")
done
# the Panda: one seed per env (steps as shipped: the 2-core budget of the session that trained them)
for e in PointsFace:pf:100000 CirclePoint:cp:60000 ThreeSpheres:ts:60000; do
  IFS=: read -r name short steps <<< "$e"
  jobs+=("--algo sac --env vs_gym/$name-v2 --seed 0 --env-kwargs robot=panda --vec dummy -n $steps --out $OUT/$short-sac-panda-s0")
done
run_one() {
  local args="$1" out="${1##*--out }"
  if [ -f "$out/model.zip" ]; then echo "done: $out"; return 0; fi
  if [ -d "$out/checkpoints" ]; then
    OMP_NUM_THREADS=1 python3 -m agents.cli train $args $RUN --resume
  elif [ -d "$out" ]; then  # stopped before its first checkpoint: nothing to keep
    OMP_NUM_THREADS=1 python3 -m agents.cli train $args $RUN --overwrite
  else
    OMP_NUM_THREADS=1 python3 -m agents.cli train $args $RUN
  fi
}
export -f run_one
export RUN
printf '%s\n' "${jobs[@]}" | xargs -d '\n' -P "${JOBS:-2}" -I{} bash -c 'run_one "$@"' _ {}
