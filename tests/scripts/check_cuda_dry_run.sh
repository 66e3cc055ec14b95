#!/usr/bin/env bash
# The GPU run's command, dry-run on the CPU back end with this build (scripts/check-cuda --device
# cpu --skip-build): every step it takes on a GPU machine runs, and its result files hold what the
# GPU run reports (parity summaries, the stage split and tile-list entries, the lifting vote, the
# Replica-scale figures).
#   check_cuda_dry_run.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -euo pipefail
src="$1"; build="$2"; work="$3"
rm -rf "$work"
mkdir -p "$work"
# A run prepared as on a CPU machine, for the train-only step (ccgs run --until associate).
"$build/bin/ccgs" generate --quiet --out "$work/room" --frames 10 --size 64x48
cat >"$work/room.yaml" <<YAML
dataset: {path: room, test_every: 5}
output: prepared
segmenter: {plugin: org.ccgs.segmenter.rgbd}
pointmap: {plugin: org.ccgs.pointmap.depth}
associator: {plugin: org.ccgs.associator.pointmap}
optimizer: {plugin: org.ccgs.optimizer.ccgs, options: {iterations: 3000}}
YAML
"$build/bin/ccgs" run --quiet --until associate "$work/room.yaml" >/dev/null
CCGS_BUILD_DIR="$build" "$src/scripts/check-cuda" --device cpu --skip-build --replica --ncu \
  --stages "$work/prepared" --out "$work/out"
work="$work/out"
python3 - "$work" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
parity = (out / "parity.txt").read_text().splitlines()
passed = [l for l in parity if l.startswith("[  PASSED  ]")]
assert len(passed) == 3 and not any("FAILED" in l for l in parity), parity  # render, optimiser, lift
stages = json.loads((out / "stages.json").read_text())
assert stages["device"] == "cpu", stages["device"]
run = stages["by_resolution"][0]
assert (run["width"], run["height"]) == (160, 120), run
assert run["sh_degree"] == 3 and run["identity_dim"] == 16, run
assert run["seconds_per_iteration"] > 0 and run["tile_entries"] > 0, run
assert len(run["ms_per_iteration_by_stage"]) >= 3, run["ms_per_iteration_by_stage"]
lift = json.loads((out / "lift.json").read_text())
assert lift["device"] == "cpu" and lift["gaussians"] == 20000 and lift["views"] == 4, lift
assert lift["seen"] > 0 and 0 < lift["labelled"] <= lift["seen"] and lift["seconds"] > 0, lift
replica = json.loads((out / "replica.json").read_text())["replica"]
assert replica["views"] >= 1 and replica["seconds_end_to_end"] > 0, replica
assert 5 < replica["heldout_psnr"] < 60, replica
assert not (out / "ncu.txt").exists()  # no Nsight Compute on the CPU back end
room = json.loads((out / "room_train.json").read_text())
assert room["iterations"] == 20 and room["device"] == "cpu" and room["gaussians"] > 100, room
assert room["held_out"]["views"] == 2 and room["held_out"]["psnr"] > 5, room
assert (out.parent / "prepared" / "field.ply").is_file()
print("check-cuda dry run: parity", len(passed), "suites;", run["seconds_per_iteration"] * 1e3, "ms/iteration;",
      "replica PSNR", replica["heldout_psnr"])
PY
# Without --device cpu it refuses a machine with no GPU, by name.
if ! command -v nvidia-smi >/dev/null 2>&1 || ! nvidia-smi -L >/dev/null 2>&1; then
  if CCGS_BUILD_DIR="$build" "$src/scripts/check-cuda" --skip-build --out "$work/gpu" 2>"$work/err"; then
    echo "check-cuda without a GPU exited 0" >&2; exit 1
  fi
  grep -q "no NVIDIA GPU is visible" "$work/err" || { cat "$work/err" >&2; exit 1; }
fi
