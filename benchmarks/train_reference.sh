#!/usr/bin/env bash
# Reproduce the committed SAC reference policy of the easy tier (models/sac-easy: seed 0 at the 350k steps its
# 30-minute run reached, docs/benchmark.md "SAC", about 30 minutes on 2 cores) and the evaluation of the base
# tiers' committed models (docs/benchmark.md, "Results on v1"). The other references, PPO's on every tier and
# SAC's on standard, hard, leaves and canopy, are the benchmark grids' median seeds, exported by
# `evaluate.py --benchmark ... --export-models models` (docs/benchmark.md); easy has no SAC grid.
# Usage: bash benchmarks/train_reference.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
declare -A TIER=([AmphibianHuntEasy-v1]=easy [AmphibianHunt-v1]=standard [AmphibianHuntHard-v1]=hard)
run=runs/ref-sac-AmphibianHuntEasy-v1
[ -f $run/model.zip ] || $PY train.py --algo sac --env AmphibianHuntEasy-v1 --timesteps 350000 --run-dir $run --seed 0 --no-progress
name=models/sac-easy
mkdir -p models
cp $run/model.zip $name.zip
cp $run/vecnormalize.pkl $name.vecnormalize.pkl
cp $run/config.yaml $name.config.yaml
rm -rf $name.tb && mkdir -p $name.tb && cp $run/tb/*/events.out.tfevents.* $name.tb/
for env in AmphibianHuntEasy-v1 AmphibianHunt-v1 AmphibianHuntHard-v1; do
  t=${TIER[$env]}
  $PY evaluate.py --agents servo,random,ppo=models/ppo-$t.zip,sac=models/sac-$t.zip --env $env \
    --episodes 200 --seed 10000 --out reports/benchmark-$t
done
