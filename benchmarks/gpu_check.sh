#!/usr/bin/env bash
# The prepared GPU check (issue 8), for a machine with a GPU (the `device` tool's `run`):
# installs the package, runs the GPU-marked tests on the GPU backend, then the benchmarks up to
# 16,384 worlds. Results go to ${OUT:-gpu-out}/ as JSON and logs; docs/performance.md records them.
#   bash benchmarks/gpu_check.sh
set -uo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-gpu-out}
mkdir -p "$OUT"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$OUT/gpu.csv" 2>&1
python3 -m venv .venv-gpu && . .venv-gpu/bin/activate
pip install --quiet -e '.[test]' > "$OUT/pip.log" 2>&1 || { echo "install failed"; tail -5 "$OUT/pip.log"; exit 1; }
dogevo export-mjcf "$OUT/dog" > /dev/null 2>&1
pytest -q -m gpu --arch gpu tests 2>&1 | tail -5 | tee "$OUT/pytest-gpu.txt"
python -m benchmarks.bench_core --arch gpu --model "$OUT/dog/dog.xml" --iterations 10 --threads 16 \
    --worlds 1024,4096,16384 --steps 500 > "$OUT/bench_core_dog.json" 2> "$OUT/bench_core.err"
python -m benchmarks.bench_scaling --arch gpu --worlds 1,64,1024,4096,16384 --resolutions 1,2,3 \
    --water-worlds 4096 > "$OUT/bench_scaling.json" 2> "$OUT/bench_scaling.err"
python -m benchmarks.bench_water --arch gpu --worlds 1024,4096,16384 --threads 16 \
    > "$OUT/bench_water.json" 2> "$OUT/bench_water.err"
cat "$OUT"/*.json
# last (the longest): the engine's accuracy tests on the GPU backend
pytest -q --arch gpu tests/tiphys 2>&1 | tail -5 | tee "$OUT/pytest-tiphys-gpu.txt"
