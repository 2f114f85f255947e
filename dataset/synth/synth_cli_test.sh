#!/usr/bin/env bash
# dfgap-synth's --camera flag end to end: each preset writes its own camera, image size and
# object scale into the manifest and the metafiles, --size keeps the preset's aspect, and an
# unknown preset is refused.
set -euo pipefail
synth=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
field() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$@"; }
"$synth" generate --out "$tmp/grip" --camera gripper --size 160 --train-objects 1 --eval-objects 1 \
  --views-per-object 1 --splits train --threads 1 >"$tmp/grip.txt" 2>/dev/null
[ "$(field "$tmp/grip/manifest.json" camera_preset)" = gripper ]
[ "$(field "$tmp/grip/manifest.json" object_scale)" = metric ]
view=$(head -1 "$tmp/grip/train/index.txt")
[ "$(field "$tmp/grip/train/metafile/$view.json" width)" = 160 ]
[ "$(field "$tmp/grip/train/metafile/$view.json" height)" = 120 ]
[ "$(field "$tmp/grip/train/metafile/$view.json" object_scale)" = 1.0 ]
grep -q "slider_button" "$tmp/grip.txt"  # the per-class summary
"$synth" generate --out "$tmp/gap" --train-objects 1 --eval-objects 1 --views-per-object 1 --splits train \
  --threads 1 >/dev/null 2>&1
[ "$(field "$tmp/gap/manifest.json" camera_preset)" = gapartnet ]
view=$(head -1 "$tmp/gap/train/index.txt")
[ "$(field "$tmp/gap/train/metafile/$view.json" height)" = 320 ]
scale=$(field "$tmp/gap/train/metafile/$view.json" object_scale)
/usr/bin/python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) > 1 else 1)" "$scale"
set +e
msg=$("$synth" generate --out "$tmp/x" --camera drone 2>&1); rc=$?
set -e
[ "$rc" != 0 ] && grep -q "camera" <<<"$msg"
echo "dfgap-synth: both presets and a bad one as expected"
