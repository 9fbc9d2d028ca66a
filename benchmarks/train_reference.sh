#!/usr/bin/env bash
# Reproduce the committed SAC reference policies (models/sac-*) and the evaluation of the base tiers' committed
# models (docs/benchmark.md, "Results on v1"): SAC on the three tiers at the step budgets its 30-minute runs reached (docs/benchmark.md,
# "SAC"), about 90 minutes on 2 cores. PPO's references are the benchmark grids' median seeds, exported by
# `evaluate.py --benchmark ... --export-models models` (docs/benchmark.md). Usage: bash benchmarks/train_reference.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
declare -A TIER=([AmphibianHuntEasy-v1]=easy [AmphibianHunt-v1]=standard [AmphibianHuntHard-v1]=hard)
declare -A SAC_STEPS=([AmphibianHuntEasy-v1]=350000 [AmphibianHunt-v1]=400000 [AmphibianHuntHard-v1]=350000)
for algo in sac; do
  for env in AmphibianHuntEasy-v1 AmphibianHunt-v1 AmphibianHuntHard-v1; do
    run=runs/ref-$algo-$env
    steps=${SAC_STEPS[$env]}
    [ -f $run/model.zip ] || $PY train.py --algo $algo --env $env --timesteps "$steps" --run-dir $run --seed 0 --no-progress
    name=models/$algo-${TIER[$env]}
    mkdir -p models
    cp $run/model.zip $name.zip
    cp $run/vecnormalize.pkl $name.vecnormalize.pkl
    cp $run/config.yaml $name.config.yaml
    rm -rf $name.tb && mkdir -p $name.tb && cp $run/tb/*/events.out.tfevents.* $name.tb/
  done
done
for env in AmphibianHuntEasy-v1 AmphibianHunt-v1 AmphibianHuntHard-v1; do
  t=${TIER[$env]}
  $PY evaluate.py --agents servo,random,ppo=models/ppo-$t.zip,sac=models/sac-$t.zip --env $env \
    --episodes 200 --seed 10000 --out reports/benchmark-$t
done
