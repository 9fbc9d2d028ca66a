#!/usr/bin/env bash
# Reproduce the committed reference policies (models/) and their evaluation (docs/benchmark.md).
# About 45 minutes on 2 cores. Usage: bash benchmarks/train_reference.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
declare -A TIER=([AmphibianHuntEasy-v1]=easy [AmphibianHunt-v1]=standard [AmphibianHuntHard-v1]=hard)
declare -A STEPS=([ppo-AmphibianHuntEasy-v1]=1500000 [ppo-AmphibianHunt-v1]=4000000 [ppo-AmphibianHuntHard-v1]=4000000
                  [sac-AmphibianHuntEasy-v1]=100000 [sac-AmphibianHunt-v1]=150000 [sac-AmphibianHuntHard-v1]=150000)
for algo in ppo sac; do
  for env in AmphibianHunt-v1 AmphibianHuntEasy-v1 AmphibianHuntHard-v1; do
    run=runs/ref-$algo-$env
    $PY train.py --algo $algo --env $env --timesteps "${STEPS[$algo-$env]}" --run-dir $run --seed 0 --no-progress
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
