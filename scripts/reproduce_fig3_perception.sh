#!/usr/bin/env bash
# Reproduces docs/results.md's "Perception in the Fig. 3 rollouts" table: the affordance
# estimator against the plant's truth, in closed loop, for the Fig. 3 bundles on the same seeds.
# OUT is the folder of scripts/reproduce_fig3.sh (its data, runs/estimator and policy runs).
# Two estimators are scored: OUT's own, trained on OUT/data's demonstrations, and one of the same
# recipe on configs/fig3/demonstrations.json (-> OUT/data_plain -> OUT/runs/estimator_plain;
# skipped when OUT/data was made from that file). For each policy and estimator:
#   a bundle (configs/fig3/export_<policy>.json; the scripted expert with the estimator's own
#   filter and the recovery on)                       -> OUT/perception/bundles/<policy>-<estimator>
#   rollouts of configs/fig3/rollouts.json under both torques, paced at 50 Hz
#                                                     -> OUT/perception/rollouts/<policy>-<estimator>/<torque>
# Writes OUT/perception.txt (per bundle and torque: task success, recoveries (false alarms), the
# confirmed z's and the raw argmax's accuracy and z's failure recall against the plant's truth,
# the shares of time of confirmed failure while the truth is not (false) and of truth failure not
# confirmed (missed), and the median failure onset to confirmation) and OUT/perception.png.
#
# Usage: scripts/reproduce_fig3_perception.sh OUT [--rollouts N] [--seed S]
#          [--episodes N]        (OUT/data_plain's; default: as many as OUT/data)
#          [--epochs N]          (the plain estimator that many epochs: smoke runs)
#          [--policies LIST]     (comma-separated; default scripted,act,cact_sa,cact_sa_ra)
#          [--max-duration S]    (ends every rollout after S seconds: smoke runs)
#          [--pace realtime|unpaced] (unpaced: the rollouts run as fast as they go: smoke runs)
# On 2 CPU cores it takes about 40 minutes after reproduce_fig3.sh. A stage whose output is newer
# than its inputs is kept.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
name=reproduce_fig3_perception.sh
usage() { sed -n '2,24p' "$0"; }
episodes=
rollouts=10
seed=100
policies=scripted,act,cact_sa,cact_sa_ra
max_duration=
pace=--realtime
parse_extra_arg() {
  case $1 in
    --policies) policies=$2 ;;
    --max-duration) max_duration=$2 ;;
    --pace) set_pace "$2" ;;
    *) return 1 ;;
  esac
}
source "$repo/scripts/reproduce_common.sh"
parse_reproduce_args "$@"
configs=$repo/configs/fig3
export EGL_PLATFORM=surfaceless
IFS=, read -r -a policy_list <<<"$policies"
[[ ${#policy_list[@]} -gt 0 ]] || { echo "$name: --policies: expected a comma-separated list, found ''" >&2; exit 2; }
for policy in "${policy_list[@]}"; do
  fig3_label "$policy" >/dev/null
  [[ $(tr , '\n' <<<"$policies" | grep -cx "$policy") == 1 ]] ||
    { echo "$name: --policies $policies: '$policy' is named twice" >&2; exit 2; }
done
[[ -f $out/data/dataset.json ]] ||
  { echo "$name: $out/data/dataset.json: no such file; run scripts/reproduce_fig3.sh OUT first" >&2; exit 1; }
for run in estimator "${policy_list[@]}"; do
  [[ $run == scripted ]] || run_finished "$out/runs/$run" || {
    found="no run.json"
    [[ -f $out/runs/$run/run.json ]] && found="status $(json_value "$out/runs/$run/run.json" "j['status']")"
    echo "$name: $out/runs/$run/run.json: expected a finished training run, found $found; run scripts/reproduce_fig3.sh OUT first" >&2
    exit 1
  }
done
cd "$out"

# An estimator by the demonstrations it was trained on (the file name of its data's config).
made_from=$(json_value data/dataset.json "j['config_source']")
estimators=(estimator)
declare -A demos_of=([estimator]=$(basename "$made_from" .json) [estimator_plain]=demonstrations)
if ! { [[ -f $made_from ]] && cmp -s "$made_from" "$configs/demonstrations.json"; }; then
  # The plain estimator: OUT's own recipe (its config.json) on the plain demonstrations.
  estimators+=(estimator_plain)
  [[ -n $episodes ]] || episodes=$(json_value data/dataset.json "j['episodes']")
  [[ -f data_plain/dataset.json ]] ||
    "$craft" generate --config "$configs/demonstrations.json" --out data_plain \
      --episodes "$episodes" --seed 0 --workers "$(nproc)" --no-images
  train_run runs/estimator_plain --config runs/estimator/config.json --data data_plain \
    "${epoch_sets[@]}"
fi

report=perception.txt
tmp_report=$(mktemp ".perception.XXXXXX")
trap 'rm -f "$tmp_report"' EXIT
printf '%-12s %-28s %-13s %s\n' policy "estimator's demonstrations" torque "$(perception_header)" \
  >"$tmp_report"
chart=()
for policy in "${policy_list[@]}"; do
  for estimator in "${estimators[@]}"; do
    bundle=perception/bundles/$policy-$estimator
    inputs=("runs/$estimator/run.json")
    [[ $policy == scripted ]] || inputs+=("runs/$policy/run.json")
    fresh "$bundle/manifest.json" "${inputs[@]}" || {
      rm -rf "$bundle"
      if [[ $policy == scripted ]]; then
        "$craft" export --estimator "runs/$estimator" --policy scripted --out "$bundle"
      else
        # With the plain estimator craft warns that the policy was trained on another z: that
        # is the comparison.
        "$craft" export --config "$configs/export_$policy.json" --estimator "runs/$estimator" \
          --policy "runs/$policy" --out "$bundle"
      fi
    }
    for torque in sufficient insufficient; do
      dir=perception/rollouts/$policy-$estimator/$torque
      fig3_duration "$policy" "$torque" "$max_duration"
      fresh "$dir/summary.json" "$bundle/manifest.json" || {
        rm -rf "$dir"
        "$craft" rollout --config "$configs/rollouts.json" --bundle "$bundle" --torque "$torque" \
          --rollouts "$rollouts" --seed "$seed" --workers "$(nproc)" ${pace:+"$pace"} --out "$dir" \
          "${duration[@]}"
      }
      row=$(perception_columns "$dir/summary.json")
      printf '%-12s %-28s %-13s %s\n' "$policy" "${demos_of[$estimator]}" "$torque" "$row" \
        >>"$tmp_report"
      chart+=(--summary "$(fig3_label "$policy")"$'\n'"z of ${demos_of[$estimator]}=$dir/summary.json")
    done
  done
done
"$craft" chart --perception "${chart[@]}" --out perception.png >/dev/null
mv "$tmp_report" "$report"
cat "$report"
