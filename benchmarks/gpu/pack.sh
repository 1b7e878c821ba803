#!/bin/bash
# Prepare what the GPU benchmarks need on the device machine, which has torch but none of our
# other packages and reaches no registry. Run in the project root (with make install done):
#     bash benchmarks/gpu/pack.sh [--all]
# (--all adds anny, usd-core, OpenImageIO, xatlas, roma and diffusers, which `run.sh generate` needs, and Ray
# with the dependencies the device's Python lacks, for `run.sh batch`)
# It writes .dev/gpu-parts/part-1 ... part-N (wheel pieces of at most 45 MiB: one part, the project
# tree, about 11 MB, and .dev/gpu fit the 64 MiB one call carries) and .dev/gpu (our wheel, the
# average body's pickle, and this folder's scripts). Then, one device call right after another (the
# machine stays warm 30 s):
#     k = 1 ... N-1:  carry [".dev/gpu-parts/part-k"]
#                     mkdir -p .dev/recv && cp .dev/gpu-parts/part-k/* .dev/recv/
#     last:           carry [".dev/gpu-parts/part-N", ".dev/gpu"]
#                     mkdir -p .dev/recv && cp .dev/gpu-parts/part-N/* .dev/recv/ && bash .dev/gpu/run.sh install tests njf
#     then:           bash .dev/gpu/run.sh sim vbd fit ncu   (each call has 10 minutes at most)
# run.sh writes its results under $OUT.
set -euo pipefail
py=.venv/bin/python
version() { $py -c "import importlib.metadata as m; print(m.version('$1'))"; }
rm -rf .dev/gpu-parts .dev/gpu && mkdir -p .dev/gpu-parts/dl .dev/gpu-parts/split .dev/gpu
$py -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 --platform manylinux_2_17_x86_64 \
  --platform manylinux2014_x86_64 -d .dev/gpu-parts/dl \
  "warp-lang==$(version warp-lang)" "newton==$(version newton)" "cholespy==$(version cholespy)" \
  "libigl==$(version libigl)" "trimesh==$(version trimesh)" \
  ${1:+"anny==$(version anny)" "usd-core==$(version usd-core)" "OpenImageIO==$(version OpenImageIO)" "xatlas==$(version xatlas)" "roma==$(version roma)"} \
  ${1:+"diffusers==$(version diffusers)" "ray==$(version ray)" "click==$(version click)" "msgpack==$(version msgpack)" "protobuf==$(version protobuf)"} \
  ${1:+"jsonschema==$(version jsonschema)" "jsonschema-specifications==$(version jsonschema-specifications)" "referencing==$(version referencing)" "rpds-py==$(version rpds-py)" "attrs==$(version attrs)"}
for w in .dev/gpu-parts/dl/*.whl; do split -b 40M -d -a 3 "$w" ".dev/gpu-parts/split/$(basename "$w")."; done
# first-fit decreasing: the fewest parts, so the fewest device calls
python3 - .dev/gpu-parts $((45 * 1024 * 1024)) <<'PY'
import os, shutil, sys
root, limit = sys.argv[1], int(sys.argv[2])
pieces = sorted(os.listdir(f"{root}/split"), key=lambda f: -os.path.getsize(f"{root}/split/{f}"))
parts: list[int] = []
for piece in pieces:
    size = os.path.getsize(f"{root}/split/{piece}")
    k = next((k for k, used in enumerate(parts) if used + size <= limit), len(parts))
    if k == len(parts):
        parts.append(0)
        os.makedirs(f"{root}/part-{k + 1}")
    parts[k] += size
    shutil.move(f"{root}/split/{piece}", f"{root}/part-{k + 1}/{piece}")
PY
part=$(ls -d .dev/gpu-parts/part-* | wc -l)
rm -rf .dev/gpu-parts/dl .dev/gpu-parts/split
$py -m pip wheel -q --no-deps --no-build-isolation -w .dev/gpu . > /dev/null
$py -c "import pickle, sys; from tailor_warp.body import build_body; open(sys.argv[1], 'wb').write(pickle.dumps(build_body()))" .dev/gpu/body.pkl
cp benchmarks/gpu/run.sh benchmarks/gpu/with_body.py benchmarks/gpu/pickled_body.py benchmarks/gpu/host_profile.py \
  benchmarks/gpu/cuda_fall.py .dev/gpu/
echo "carry .dev/gpu-parts/part-1 ... part-$part one per call, then .dev/gpu:"; du -sh .dev/gpu-parts/part-* .dev/gpu | sed 's/^/  /'
