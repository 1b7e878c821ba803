#!/bin/bash
# The GPU figures of benchmarks/README.md, on the device machine (see pack.sh for the set-up).
# Usage, in the project root there: bash .dev/gpu/run.sh STAGE ... with stages
#   install  reassemble the wheel pieces carried into .dev/recv and install them into .dev/site
#   retail   reinstall our wheel from .dev/gpu after a code change (carry .dev/gpu again)
#   tests    the device-parametrized kernel and drape tests on cuda:0
#   fitgraph the CUDA-graph fit's tests, then bench fit replayed from the graph and with --eager
#   together an outfit's garments fitted together in one CUDA graph against one after another (bench fit)
#   ism      one ISM fit iteration at SD3.5-medium size and the 600-iteration projection; pack.sh --all
#   njf sim vbd fit ncu   the benchmarks (ncu: DRAM bytes and kernel time of one 40k-vertex NJF step)
#   generate the whole pipeline on CUDA, twice (the first compiles the kernels); pack.sh --all
#   warm, batch  Anny's model built there and the kernels compiled, then `tailor bench batch --generate`
#            through the local pool and Ray on the one GPU (EXECUTORS, WORKERS processes sharing it, AVATARS,
#            GPUS_PER_JOB for Ray: 1/WORKERS lets WORKERS jobs share the GPU); pack.sh --all
#   avatar   after warm: one avatar with its garments fitted together, then one with them fitted one by one
#   inprocess Anny's model built there, then three avatars in one process (the first compiles the kernels; the
#            others are a batch worker's warm avatars) and a fourth under the profiler (the GPU's busy share per
#            stage); pack.sh --all
#   fitprofile the outfit's fit under the profiler (bench fit --profile), and the profiler's own CUDA test
#   anny     Anny's model built there (its cache), so that a later call's first avatar does not pay for it
#   hostprofile one avatar (it compiles the kernels), then a warm one under Python's profiler (host_profile.py):
#            the host functions that take the time the GPU is idle; pack.sh --all
#   fall     a sheet's free fall on cuda:0 and the CPU, the drape's coarse correction against Newton's PCG (cuda_fall.py)
# Each stage writes its output under $OUT.
# libigl keeps its default threads, as a user's run does (bench njf's reference sets IGL_NUM_THREADS=1 itself,
# so that its side and Warp's compare one thread each)
export PYTHONPATH=$PWD/.dev/site PYTHONUNBUFFERED=1
R="$PWD/.dev/gpu/with_body.py $PWD/.dev/gpu/body.pkl"
# the tailor command; -P and batch's cd /tmp: the checkout's tailor_warp/ folder (no templates/ in it)
# must not shadow the installed package, neither here nor in Ray's workers, which put the driver's cwd on sys.path
T="python3 -P -c 'import sys; from tailor_warp.cli import main; sys.exit(main())'"
anny_model() {  # Anny's model built on the machine (it caches it), timed
  python3 -c "import time; t = time.perf_counter(); from tailor_warp.body import build_body; build_body(); print(f'anny model build {time.perf_counter() - t:.1f} s')" 2>&1 | tail -1 | tee $OUT/anny.txt
}
for stage in "$@"; do case $stage in
install)
  cd .dev && mkdir -p wheels site
  for first in recv/*.whl.000; do name=$(basename "$first" .000); cat recv/"$name".* > wheels/"$name"; done
  cp gpu/*.whl wheels/
  python3 -m pip install -q --no-index --no-deps --no-compile --upgrade --target site wheels/*.whl 2>&1 | tail -2
  cd ..
  nvidia-smi --query-gpu=name,memory.total,clocks.max.memory,driver_version --format=csv | tee $OUT/gpu.txt
  python3 -c "import warp as wp, torch; wp.init(); print(wp.get_devices(), torch.cuda.get_device_name(), torch.__version__)" 2>&1 | tail -2 | tee -a $OUT/gpu.txt ;;
retail)  # the project wheel again, after a code change
  python3 -m pip install -q --no-index --no-deps --no-compile --upgrade --target .dev/site .dev/gpu/*.whl 2>&1 | tail -2 ;;
fitgraph)  # the fit replayed from one CUDA graph: its CUDA tests (body from the pickle), then bench fit graph vs --eager
  REPO=$PWD; (cd /tmp && TAILOR_BODY_PICKLE=$REPO/.dev/gpu/body.pkl PYTHONPATH=$PYTHONPATH:$REPO/.dev/gpu timeout 300 python3 -m pytest \
    $REPO/tests/test_kernels.py $REPO/tests/test_fit.py -k cuda -p pickled_body -q -p no:cacheprovider --rootdir=$REPO) 2>&1 | tail -60 | tee $OUT/fitgraph_tests.txt
  for mode in "" --eager; do
    timeout 150 python3 $R fit --device cuda $mode 2>&1 | grep -E '^\{|Error|error|Traceback' | tee -a $OUT/fit.jsonl
  done ;;
together)
  timeout 300 python3 $R fit --device cuda --template tshirt,trousers 2>&1 | grep -E '^\{|Error|error|Traceback' | tee $OUT/fit_together.jsonl ;;
avatar)
  for mode in "" --fit-one-by-one; do
    eval timeout 200 $T bench generate --device cuda --json $mode 2>&1 | grep -E '^\{|Error|error|Traceback' | tee -a $OUT/generate.jsonl
  done ;;
tests)
  REPO=$PWD; (cd /tmp && timeout 300 python3 -m pytest $REPO/tests/test_kernels.py $REPO/tests/test_sim.py -k "cuda or relaxed" -q -p no:cacheprovider --rootdir=$REPO) 2>&1 | tail -25 | tee $OUT/tests.txt ;;
njf)
  timeout 240 python3 $R njf --device cuda --steps 5 --warmup 2 2>&1 | grep -E '^\{|Error|error' | tee $OUT/njf.jsonl
  timeout 120 python3 $R njf --device cuda --steps 5 --warmup 2 --no-reference --samples 200000 2>&1 | grep -E '^\{|Error' | tee -a $OUT/njf.jsonl ;;
sim)
  timeout 400 python3 $R sim --device cuda --particles 5000,10000,20000 --compare-eager 2>&1 | grep -E '^\{|Error|error' | tee $OUT/sim.jsonl ;;
generate)  # needs the anny, usd-core, OpenImageIO and xatlas wheels too (pack.sh --all); the first run compiles
  for run in compile timed; do
    timeout 280 python3 $R generate --device cuda 2>&1 | grep -E '^\{|Error|error' | tee $OUT/generate_$run.jsonl
  done ;;
warm)  # Anny's model built on the machine, then one avatar, which compiles the CUDA kernels into Warp's cache
  python3 -c "import time; t = time.perf_counter(); from tailor_warp.body import build_body; build_body(); print(f'anny model build {time.perf_counter() - t:.1f} s')" 2>&1 | tail -1 | tee $OUT/warm.txt
  eval timeout 400 $T bench generate --device cuda --json 2>&1 | grep -E '^\{|Error|error' | tee -a $OUT/warm.txt ;;
batch)  # after warm: the same generate jobs through the local pool and Ray, WORKERS (default 1) at a time on the one GPU
  (cd /tmp && eval timeout 560 $T bench batch --generate --device cuda --executors ${EXECUTORS:-local,ray} --workers ${WORKERS:-1} --avatars ${AVATARS:-2} --gpus-per-job ${GPUS_PER_JOB:-1} --json) 2>&1 \
    | grep -E '^\{|Error|error|Traceback' | tee -a $OUT/batch.jsonl ;;
inprocess)
  anny_model
  eval timeout 500 $T bench generate --device cuda --avatars 3 --profile --json 2>&1 | grep -E '^\{|Error|error|Traceback' | tee $OUT/generate_in_process.jsonl ;;
anny)
  anny_model ;;
fall)
  REPO=$PWD; (cd /tmp && timeout 200 python3 $REPO/.dev/gpu/cuda_fall.py $REPO/tests) 2>&1 | grep -E 'fell|Error|error' | tee $OUT/cuda_fall.txt ;;
hostprofile)
  timeout 500 python3 $PWD/.dev/gpu/host_profile.py $OUT --device cuda 2>&1 | grep -vE '^Module |took [0-9.]+ ms' | tail -240 > $OUT/host_profile.txt; head -3 $OUT/host_profile.txt ;;
fitprofile)  # the outfit's fit under the profiler, and the profiler's own CUDA test
  timeout 200 python3 $R fit --device cuda --template tshirt,trousers --profile 2>&1 | grep -E '^\{|Error|error|Traceback' | tee $OUT/fit_profile.jsonl
  REPO=$PWD; (cd /tmp && timeout 100 python3 -m pytest $REPO/tests/test_gpu_busy.py -q -p no:cacheprovider --rootdir=$REPO) 2>&1 | tail -4 | tee $OUT/tests_gpu_busy.txt ;;
ism)  # needs the diffusers wheel (pack.sh --all); transformers is on the machine
  timeout 500 python3 $R ism --device cuda --iterations 6 2>&1 | grep -E '^\{|Error|error|Traceback' | tee $OUT/ism.jsonl ;;
vbd)
  timeout 200 python3 $R sim --device cuda --solver vbd --particles 5000 --frames 60 2>&1 | grep -E '^\{|Error|error' | tee $OUT/vbd.jsonl ;;
fit)
  timeout 300 python3 $R fit --device cuda 2>&1 | grep -E '^\{|Error|error' | tee $OUT/fit.jsonl
  timeout 200 python3 $R fit --device cuda --template skirt_aline 2>&1 | grep -E '^\{|Error' | tee -a $OUT/fit.jsonl ;;
ncu)
  n=40000
  timeout 300 ncu --nvtx --nvtx-include "njf step/" --csv --metrics dram__bytes_read.sum,dram__bytes_write.sum,gpu__time_duration.sum \
    python3 $R njf --device cuda --vertices $n --steps 1 --warmup 2 --no-reference > $OUT/ncu_$n.csv 2>$OUT/ncu_$n.err
  tail -3 $OUT/ncu_$n.err
  python3 - $OUT/ncu_$n.csv $n <<'PY' 2>&1 | tee $OUT/ncu_summary.txt
import csv, sys, collections
rows = list(csv.reader(open(sys.argv[1])))
h = next(i for i, r in enumerate(rows) if "Kernel Name" in r)
head, rows = rows[h], [r for r in rows[h + 1:] if len(r) == len(rows[h])]
name, metric, value, unit = (head.index(k) for k in ("Kernel Name", "Metric Name", "Metric Value", "Metric Unit"))
tot = collections.Counter(); per = collections.defaultdict(collections.Counter)
scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "byte": 1, "Kbyte": 1e3, "Mbyte": 1e6, "Gbyte": 1e9, "nsecond": 1e-9, "usecond": 1e-6, "msecond": 1e-3, "second": 1}
for r in rows:
    v = float(r[value].replace(",", "")) * scale.get(r[unit], 1)
    tot[r[metric]] += v; per[r[name][:60]][r[metric]] += v
b = tot["dram__bytes_read.sum"] + tot["dram__bytes_write.sum"]; t = tot["gpu__time_duration.sum"]
print(f"vertices={sys.argv[2]} kernels={len(rows)//3} dram_bytes={b:.4g} kernel_time_s={t:.4g} kernel_bw_GBps={b/t/1e9:.1f}")
for k, m in sorted(per.items(), key=lambda kv: -kv[1]["gpu__time_duration.sum"])[:10]:
    print(f"  {k}: {m['gpu__time_duration.sum']*1e3:.3f} ms, {(m['dram__bytes_read.sum']+m['dram__bytes_write.sum'])/1e6:.2f} MB")
PY
  ;;
esac; done
