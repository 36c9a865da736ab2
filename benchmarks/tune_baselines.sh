#!/usr/bin/env bash
# The command behind baselines/configs/*.yaml: every analytic policy x env x robot tuned with `vs-gym tune` on the
# tuning seeds (agents/seeds.py: 100000..100019, disjoint from every suite), objective "success first, then median
# time to success". Grids reach past the winners (gains of 16-48 saturate the speed limits in the first steps).
# Usage: bash benchmarks/tune_baselines.sh   (about 40 min on 2 cores)
set -euo pipefail
G="lambda=0.5,1,2,4,8,12,16,24,32,48"
for robot in free panda; do
  for env in PointsFace CirclePoint ThreeSpheres; do
    for p in ibvs pbvs; do
      vs-gym tune --policy "$p" --env "vs_gym/$env-v2" --robot "$robot" --grid "$G" --episodes 20
    done
  done
  for p in nf image-potential barrier-potential; do
    vs-gym tune --policy "$p" --env vs_gym/PointsFace-v2 --robot "$robot" --grid "$G" --episodes 20
  done
  for env in CirclePoint ThreeSpheres; do
    vs-gym tune --policy planned-ibvs --env "vs_gym/$env-v2" --robot "$robot" \
      --grid "lambda=0.05,0.1,0.2,0.3" lambda2=0.06,0.12,0.2,0.3,0.5 --episodes 20
  done
done
