#!/usr/bin/env bash
# Sensor faults in the closed loop (docs/reliability.md): every fault type, injected at two
# onsets under both torque conditions, through a bundle's runtime; then the same seeds with no
# fault, with sensor health on and off, to show it changes nothing on a live skin.
#   scripts/measure_faults.sh BUNDLE OUT [ROLLOUTS]
# Prints one line per run and writes OUT/faults.md, the table docs/reliability.md quotes.
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 BUNDLE OUT [ROLLOUTS]" >&2
  exit 2
fi
bundle=$1
out=$2
rollouts=${3:-10}
craft=${CRAFT:-craft}
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}
mkdir -p "$out"

run() {  # name, extra flags
  "$craft" -q rollout --bundle "$2" --rollouts "$rollouts" --workers 2 --seed 100 --no-timeline \
    --out "$out/$1" "${@:3}" | tail -1
}

for torque in sufficient insufficient; do
  for fault in frozen saturated dropout clock; do
    for at in 3.0 5.0; do
      run "$fault-$torque-$at" "$bundle" --torque "$torque" --fault "$fault" --fault-at "$at" \
        --fault-for 1.0 --max-duration 30
    done
  done
done

# The same seeds without a fault, sensor health on and off (an A/B in one bundle's weights).
off="$out/bundle-health-off"
rm -rf "$off"
cp -r "$bundle" "$off"
/usr/bin/python3 - "$off" <<'EOF'
import hashlib, json, pathlib, sys
root = pathlib.Path(sys.argv[1])
manifest = json.loads((root / "manifest.json").read_text())
manifest.setdefault("sensor_health", {})["enabled"] = False
(root / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
EOF
for torque in sufficient insufficient; do
  run "none-$torque-on" "$bundle" --torque "$torque"
  run "none-$torque-off" "$off" --torque "$torque"
done

/usr/bin/python3 - "$out" <<'EOF'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
rows = ["| run | injected | detected | latency p50 / max (ms) | recoveries during the fault | "
        "success rate |", "|---|---|---|---|---|---|"]
for summary in sorted(out.glob("*/summary.json")):
    s = json.loads(summary.read_text())
    f = s.get("faults")
    if f is None:
        rows.append(f"| {summary.parent.name} ({s['sensor_fault_steps']} steps flagged) | - | - "
                    f"| - | - | {s['success_rate']:.2f} |")
        continue
    lat = f["detection_latency_ms"]
    fmt = lambda v: "-" if v is None else f"{v:.0f}"
    rows.append(f"| {summary.parent.name} | {f['injected']} | {f['detected']} | "
                f"{fmt(lat['p50'])} / {fmt(lat['max'])} | {f['false_recoveries']} | "
                f"{s['success_rate']:.2f} |")
def outcomes(name):
    s = json.loads((out / name / "summary.json").read_text())
    return [(r["success"], r["recovery_starts_s"], r["duration_s"]) for r in s["rollouts"]]
for torque in ("sufficient", "insufficient"):
    same = outcomes(f"none-{torque}-on") == outcomes(f"none-{torque}-off")
    rows.append(f"\nNo fault, {torque} torque: sensor health on and off give "
                f"{'identical' if same else 'DIFFERENT'} rollouts (outcomes, recovery start "
                f"times, durations).")
(out / "faults.md").write_text("\n".join(rows) + "\n")
print("\n".join(rows))
EOF
