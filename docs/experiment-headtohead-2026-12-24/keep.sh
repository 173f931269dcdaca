#!/bin/bash
# copy the finished cells of an experiment folder (result.json, policy.json, metrics.csv, config.json, and the
# same of their finished stages) into DEST: everything the tables and a later restore need, no checkpoints or logs
src=${1:?usage: keep.sh RUN_FOLDER DEST}; dest=$(realpath -m "${2:?usage: keep.sh RUN_FOLDER DEST}")
cd "$src" || exit 1
for r in */legs*/seed*/result.json; do
  d=$(dirname "$r")
  mkdir -p "$dest/$d"
  for f in result.json policy.json metrics.csv config.json adopted.json; do [ -f "$d/$f" ] && cp "$d/$f" "$dest/$d/"; done
  for st in "$d"/*/done; do
    [ -f "$st" ] || continue
    s=$(dirname "$st"); mkdir -p "$dest/$s"
    for f in done policy.json metrics.csv config.json; do [ -f "$s/$f" ] && cp "$s/$f" "$dest/$s/"; done
  done
done
