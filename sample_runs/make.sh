#!/usr/bin/env bash
# Regenerates every sample run from tasks/ (run from the repository root):
#   bash sample_runs/make.sh
# Each log is `xjac plan tasks/NAME.yaml -o sample_runs/NAME.mcap --json > sample_runs/NAME.json`;
# for the avoidance examples also `--method pseudoinverse` into NAME.pinv.mcap / NAME.pinv.json,
# so the difference can be seen in Foxglove and in `xjac analyze`. Exit code 3 (stopped at a
# singularity or a collision) is expected for some examples.
set -u
cd "$(dirname "$0")/.."
run() {
  xjac plan "tasks/$1.yaml" -o "sample_runs/$2.mcap" --json "${@:3}" > "sample_runs/$2.json" 2> /dev/null
  code=$?
  if [ "$code" -ne 0 ] && [ "$code" -ne 3 ]; then
    echo "xjac plan tasks/$1.yaml $* failed with exit code $code" >&2
    exit 1
  fi
  echo "$2: exit $code"
}
for task in tasks/*.yaml; do
  name=$(basename "$task" .yaml)
  run "$name" "$name"
  case "$name" in
    avoid_class*|figure1_cylinder) run "$name" "$name.pinv" --method pseudoinverse ;;
  esac
done
python sample_runs/plot_timing.py && echo "switch_timed_speeds.png: written"
xjac animate sample_runs/ex3_2_class4_obstacle.mcap -o sample_runs/ex3_2_class4_obstacle.gif --fps 12 && echo "ex3_2_class4_obstacle.gif: written"
xjac sweep tasks/sweeps/class4_position.yaml -o sample_runs/sweep_class4_position.csv --workers 2 --plot sample_runs/sweep_class4_position.png
xjac layout sample_runs/ex3_2_singular.mcap -o sample_runs/xjac.foxglove-layout.json
xjac atlas tasks/ex3_2_singular.yaml --plot sample_runs/ex3_2_singular.atlas.png > /dev/null && echo "ex3_2_singular.atlas.png: written"
xjac analyze sample_runs/tray_level.mcap --plot sample_runs/tray_level.png > /dev/null && echo "tray_level.png: written"
xjac atlas tasks/four_link_atlas.yaml --plot sample_runs/four_link_atlas.atlas.png > /dev/null && echo "four_link_atlas.atlas.png: written"
xjac atlas tasks/iiwa_fold.yaml --plot sample_runs/iiwa_fold.atlas.png --json > sample_runs/iiwa_fold.atlas.json && echo "iiwa_fold.atlas: written"
for name in laps_ex3_1 panda_circle; do
  xjac compare "tasks/$name.yaml" -o "sample_runs/$name.compare.csv" --plot "sample_runs/$name.compare.png" > "sample_runs/$name.compare.txt" && echo "$name.compare: written"
done
for log in figure1_cylinder figure1_cylinder.pinv; do
  xjac analyze "sample_runs/$log.mcap" --plot "sample_runs/$log.png" > /dev/null; echo "$log.png: written"
done
