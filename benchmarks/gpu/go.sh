#!/bin/bash
# One warm device session's figures, after run.sh install: bash .dev/gpu/go.sh STAGE ...
#   texture  render + bake and the procedural rows (tailor bench texture --device cuda), then the CUDA render tests
#   hair     preview and render densities of three styles (tailor bench hair --device cuda)
#   njf      the NJF step against the honest CUDA reference (tailor bench njf --device cuda)
# Each writes JSON rows under $OUT; the average Anny body comes from its pickle (with_body.py).
export PYTHONPATH=$PWD/.dev/site PYTHONUNBUFFERED=1 IGL_NUM_THREADS=1
R="$PWD/.dev/gpu/with_body.py $PWD/.dev/gpu/body.pkl"
for stage in "$@"; do case $stage in
texture) timeout 200 python3 $R texture --device cuda --repeats 5 --patterns solid,stripes,leather 2>&1 | grep -E '^\{|Error|error|Traceback' | tee $OUT/texture.jsonl
  REPO=$PWD; (cd /tmp && timeout 150 python3 -m pytest $REPO/tests/test_texture_render.py -q -p no:cacheprovider --rootdir=$REPO) 2>&1 | tail -4 | tee $OUT/texture_tests.txt ;;
hair) timeout 240 python3 $R hair --device cuda --styles straight,curly,afro --densities preview,render 2>&1 | grep -E '^\{|Error|error|Traceback' | tee $OUT/hair.jsonl ;;
njf) timeout 240 python3 $R njf --device cuda --steps 5 --warmup 2 2>&1 | grep -E '^\{|Error|error|Traceback' | tee $OUT/njf.jsonl ;;
esac; done
