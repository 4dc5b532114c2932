#!/usr/bin/env bash
# Regenerates every sample run from tasks/ (run from the repository root):
#   bash sample_runs/make.sh
# Each log is `xjac plan tasks/NAME.yaml -o sample_runs/NAME.mcap --json > sample_runs/NAME.json`;
# exit code 3 (stopped at a singularity) is expected for the singular examples.
set -u
cd "$(dirname "$0")/.."
for task in ex3_1_manipulability ex3_1_closed_chain ex3_2_class4_obstacle ex3_2_singular four_link_line; do
  xjac plan "tasks/$task.yaml" -o "sample_runs/$task.mcap" --json > "sample_runs/$task.json" 2> /dev/null
  code=$?
  if [ "$code" -ne 0 ] && [ "$code" -ne 3 ]; then
    echo "xjac plan tasks/$task.yaml failed with exit code $code" >&2
    exit 1
  fi
  echo "$task: exit $code"
done
