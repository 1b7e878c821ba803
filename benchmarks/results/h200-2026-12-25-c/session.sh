#!/bin/bash
# This session's device steps (2026-12-25, third), beside run.sh (copy into .dev/gpu with the wheels):
#   new   our wheel (the settle's model kept across passes): `tailor bench generate --device cuda --avatars 3 --json`
#   old   6b99d1c's wheel (.dev/gpu/old: a model built for every settle pass), the same command
export PYTHONPATH=$PWD/.dev/site PYTHONUNBUFFERED=1
T="python3 -P -c 'import sys; from tailor_warp.cli import main; sys.exit(main())'"
n=0
while [ $# -gt 0 ]; do n=$((n + 1)); case $1 in
new)
  (cd /tmp && eval timeout 500 $T bench generate --device cuda --avatars 3 --json) 2>&1 \
    | grep -E '^\{|Error|error|Traceback' | tee $OUT/new_$n.jsonl ;;
old)
  python3 -m pip install -q --no-index --no-deps --no-compile --upgrade --target .dev/site_old .dev/gpu/old/*.whl 2>&1 | tail -2
  (cd /tmp && PYTHONPATH=$OLDPWD/.dev/site_old:$PYTHONPATH eval timeout 400 $T bench generate --device cuda --avatars 3 --json) 2>&1 \
    | grep -E '^\{|Error|error|Traceback' | tee $OUT/old_$n.jsonl ;;
esac; shift; done
