#!/bin/bash
# This session's device steps (2026-12-25), beside run.sh: old (the previous commit's wheel, three avatars in one
# process), cudatests (the CUDA stream tests of the texture and previews)
export PYTHONPATH=$PWD/.dev/site PYTHONUNBUFFERED=1
for stage in "$@"; do case $stage in
old)
  python3 -m pip install -q --no-index --no-deps --no-compile --upgrade --target .dev/site_old .dev/gpu/old/*.whl 2>&1 | tail -2
  (cd /tmp && PYTHONPATH=$OLDPWD/.dev/site_old:$PYTHONPATH timeout 400 python3 -P -c 'import sys; from tailor_warp.cli import main; sys.exit(main())' \
    bench generate --device cuda --avatars 3 --json) 2>&1 | grep -E '^\{|Error|error|Traceback' | tee $OUT/old_generate_in_process.jsonl ;;
cudatests)
  REPO=$PWD; (cd /tmp && timeout 300 python3 -m pytest $REPO/tests/test_preview.py $REPO/tests/test_texture_stage.py $REPO/tests/test_sim.py \
    -k "cuda or garbage" -q -p no:cacheprovider --rootdir=$REPO) 2>&1 | tail -8 | tee $OUT/cuda_tests.txt ;;
esac; done
