#!/usr/bin/env bash
# The command behind baselines/configs/*.yaml: every analytic policy x env x robot tuned with `vs-gym tune` on the
# tuning seeds (agents/seeds.py: 100000..100019, disjoint from every suite), objective "success first, then median
# time to success". Grids reach past the winners (gains of 16-48 saturate the speed limits in the first steps).
# The robust tier's gains (free camera; written under each entry's `tiers: robust`, used by the robust suites only)
# are tuned under that tier's wrappers, with the settle gain schedule in the grid (settle_scale 1: no schedule).
# IBVS's easy grid has the schedule too (scale 1 listed first there, so a tie keeps the plain law): on CirclePoint,
# whose goal set has directions the image does not see, a full-gain IBVS can drift along them under 2 px and never
# settle. The grids and their order are those that wrote the shipped files (ties keep the grid's order).
# Usage: bash benchmarks/tune_baselines.sh [easy|robust|all]   (easy about 40 min, robust about 25 min on 2 cores)
set -euo pipefail
TIER="${1:-all}"
G="lambda=0.5,1,2,4,8,12,16,24,32,48"
if [[ "$TIER" == easy || "$TIER" == all ]]; then
  for robot in free panda; do
    for env in PointsFace CirclePoint ThreeSpheres; do
      vs-gym tune --policy ibvs --env "vs_gym/$env-v2" --robot "$robot" --grid "$G" settle_px=2 \
        settle_scale=1,0.1,0.01 --episodes 20 --write-shipped
      vs-gym tune --policy pbvs --env "vs_gym/$env-v2" --robot "$robot" --grid "$G" --episodes 20 --write-shipped
    done
    for p in nf image-potential barrier-potential; do
      vs-gym tune --policy "$p" --env vs_gym/PointsFace-v2 --robot "$robot" --grid "$G" --episodes 20 --write-shipped
    done
    for env in CirclePoint ThreeSpheres; do
      vs-gym tune --policy planned-ibvs --env "vs_gym/$env-v2" --robot "$robot" \
        --grid "lambda=0.05,0.1,0.2,0.3" lambda2=0.06,0.12,0.2,0.3,0.5 --episodes 20 --write-shipped
    done
  done
fi
if [[ "$TIER" == robust || "$TIER" == all ]]; then
  R=(--tier robust --episodes 20 --write-shipped)
  S=(settle_px=2 settle_scale=0.01,0.03,1)
  GR="lambda=1,2,4,8,16,32"
  for env in PointsFace CirclePoint ThreeSpheres; do
    for p in ibvs pbvs; do
      vs-gym tune --policy "$p" --env "vs_gym/$env-v2" --grid "$GR" "${S[@]}" "${R[@]}"
    done
  done
  for p in nf image-potential barrier-potential; do
    vs-gym tune --policy "$p" --env vs_gym/PointsFace-v2 --grid "$GR" "${S[@]}" "${R[@]}"
  done
  for env in CirclePoint ThreeSpheres; do
    vs-gym tune --policy planned-ibvs --env "vs_gym/$env-v2" --grid "lambda=0.05,0.1,0.2" lambda2=0.2,0.5 \
      "${S[@]}" "${R[@]}"
  done
  # the planner's final IBVS: its gain (CirclePoint keeps the truncated pseudo-inverse of its plain options)
  vs-gym tune --policy visibility-planner --env vs_gym/PointsFace-v2 \
    --grid "ibvs={gain: 2},{gain: 4},{gain: 8},{gain: 16}" "${S[@]}" "${R[@]}"
  vs-gym tune --policy visibility-planner --env vs_gym/CirclePoint-v2 \
    --grid "ibvs={gain: 1, rcond: 0.01},{gain: 2, rcond: 0.01},{gain: 4, rcond: 0.01}" "${S[@]}" "${R[@]}"
  vs-gym tune --policy visibility-planner --env vs_gym/ThreeSpheres-v2 \
    --grid "ibvs={gain: 2},{gain: 4},{gain: 8},{gain: 24}" "${S[@]}" "${R[@]}"
fi
