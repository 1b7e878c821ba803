#!/bin/bash
# This session's device steps (2026-12-25, second), beside run.sh (copy into .dev/gpu with the wheels):
#   new JOBS   our wheel: `tailor bench generate --device cuda --avatars 3 --jobs JOBS --json` (JOBS 2 adds --profile)
#   old        the previous commit's wheel (.dev/gpu/old), three avatars in one process (it has no --jobs: one process)
export PYTHONPATH=$PWD/.dev/site PYTHONUNBUFFERED=1
T="python3 -P -c 'import sys; from tailor_warp.cli import main; sys.exit(main())'"
while [ $# -gt 0 ]; do case $1 in
new)
  jobs=$2; shift
  extra=$([ "$jobs" = 2 ] && echo --profile)
  (cd /tmp && eval timeout 500 $T bench generate --device cuda --avatars 3 --jobs $jobs $extra --json) 2>&1 \
    | grep -E '^\{|Error|error|Traceback' | tee $OUT/generate_jobs_$jobs.jsonl ;;
old)
  python3 -m pip install -q --no-index --no-deps --no-compile --upgrade --target .dev/site_old .dev/gpu/old/*.whl 2>&1 | tail -2
  (cd /tmp && PYTHONPATH=$OLDPWD/.dev/site_old:$PYTHONPATH eval timeout 400 $T bench generate --device cuda --avatars 3 --json) 2>&1 \
    | grep -E '^\{|Error|error|Traceback' | tee $OUT/old_generate.jsonl ;;
esac; shift; done
