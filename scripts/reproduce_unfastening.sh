#!/usr/bin/env bash
# Reproduces docs/results.md's "Real unfastening data" table: the affordance estimator on the
# real unfastening cycles of a cordless nutrunner (AAAipa/dataset_unfastening, Fraunhofer IPA,
# CC BY 4.0), on each published split, against the published accuracy 0.98.
# For each split S:
#   OUT/data/S/{train,test}   the cycles as episodes (examples/unfastening/convert.py), labelled
#                             from the folders' outcomes by craft label (the torque's onset)
#   OUT/runs/S/cwt_cnn        configs/unfastening/estimator_cwt_cnn.json trained on S/train;
#                             val/ its scores on the validation part cut from S/train (the only
#                             scores any setting was chosen on), test/ on S/test
#   OUT/runs/S/seq_mlp        the same for configs/unfastening/estimator_seq_mlp.json
#   OUT/runs/S/baseline/test  bench/unfastening_baseline.py (logistic regression on window
#                             statistics of the same history), trained on the same episodes
# then OUT/unfastening.json, OUT/unfastening.md and the figure OUT/unfastening_dataset1.png
# (scripts/unfastening_report.py).
#
# Usage: scripts/reproduce_unfastening.sh OUT [--splits dataset1,...] [--source ARCHIVE]
#          [--limit N]    (N cycles per class and part: smoke runs)  [--epochs N]
# ARCHIVE: unfastening_json.tar.xz (default: the copy in ../shared/data/unfastening beside the
# repository). About 20 minutes for the six splits on 2 CPU cores. Stages whose output exists
# in OUT are kept.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
name=reproduce_unfastening.sh
usage() { sed -n '2,21p' "$0"; }
splits=dataset1,dataset2,dataset3,dataset4,dataset5,dataset6
source_archive=$repo/../shared/data/unfastening/unfastening_json.tar.xz
limit=0
parse_extra_arg() {
  case $1 in
    --splits) splits=$2 ;;
    --source) source_archive=$2 ;;
    --limit) limit=$2 ;;
    *) return 1 ;;
  esac
}
source "$repo/scripts/reproduce_common.sh"
parse_reproduce_args "$@"
[[ -e $source_archive ]] || {
  echo "$name: $source_archive: expected the data set's unfastening_json.tar.xz (--source)" >&2
  exit 1
}
configs=$repo/configs/unfastening
py=/usr/bin/python3
# The torque's contact onset: the tool's first samples are the engagement itself (3-4 samples
# of a 0.03 s baseline), so a fixed level above the start's torque, not its noise, marks it.
label_flags=(--baseline-s 0.03 --level 0.03)
mkdir -p "$out/data" "$out/runs"

convert() {
  local split=$1
  [[ -f $out/data/$split/test/outcomes.csv ]] && return 0
  "$py" "$repo/examples/unfastening/convert.py" "$source_archive" --out "$out/data" \
    --splits "$split" --limit "$limit"
  for part in train test; do
    "$craft" label "$out/data/$split/$part" --outcomes "$out/data/$split/$part/outcomes.csv" \
      "${label_flags[@]}"
  done
}

# Trains MODEL on SPLIT's train part, then scores it on the validation part and the test part.
estimator() {
  local split=$1 model=$2 run=$out/runs/$1/$2
  train_run "$run" --config "$configs/estimator_$model.json" --data "$out/data/$split/train" \
    "${epoch_sets[@]}"
  for part in val test; do
    fresh "$run/$part/eval.json" "$run/run.json" && continue
    if [[ $part == val ]]; then
      "$craft" eval --run "$run"
    else
      "$craft" eval --run "$run" --test "$out/data/$split/test"
    fi
    rm -rf "$run/$part.tmp" && mkdir "$run/$part.tmp"
    mv "$run/eval.json" "$run/online_steps.jsonl" "$run/confusion.png" "$run/$part.tmp/"
    rm -rf "$run/$part" && mv "$run/$part.tmp" "$run/$part"
  done
}

baseline() {
  local split=$1 cnn=$out/runs/$1/cwt_cnn run=$out/runs/$1/baseline
  fresh "$run/test/eval.json" "$cnn/run.json" && return 0
  "$py" "$repo/bench/unfastening_baseline.py" --train "$out/data/$split/train" \
    --test "$out/data/$split/test" --config "$cnn/config.json" --split "$cnn/split.json" \
    --out "$run/test"
}

IFS=, read -r -a split_list <<<"$splits"
for split in "${split_list[@]}"; do
  echo "== $split"
  convert "$split"
  estimator "$split" cwt_cnn
  estimator "$split" seq_mlp
  baseline "$split"
done
"$py" "$repo/scripts/unfastening_report.py" "$out" --splits "$splits" \
  --figure-split "${split_list[0]}"
