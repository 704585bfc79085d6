#!/usr/bin/env bash
# Run where pip reaches the package index, before the GPU check on an offline GPU machine: the
# wheels such a machine (Python 3.12 with numpy, scipy, matplotlib, opencv, tqdm, rich, colorama
# and pytest) lacks, into .whl/ (git-ignored), to copy along. MuJoCo stays behind to keep the copy
# small: the GPU benchmarks then report tiphys alone (their MuJoCo columns are measured on the CPU).
#   bash benchmarks/gpu_wheels.sh
#   then: run(command="bash benchmarks/gpu_check.sh", carry=[".whl"])
set -euo pipefail
cd "$(dirname "$0")/.."
grep -qx '/.whl/' .git/info/exclude 2>/dev/null || echo '/.whl/' >> .git/info/exclude
rm -rf .whl && mkdir .whl
plat=(--platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 --platform manylinux_2_17_x86_64
      --platform manylinux2014_x86_64 --platform manylinux1_x86_64)
for pkg in taichi==1.7.4 dill==0.4.1 trimesh==5.2.5; do
    python3 -m pip download --quiet --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
        "${plat[@]}" -d .whl "$pkg"
done
ls -l .whl
du -cb .whl/*.whl | tail -1 | awk '{printf "%.1f MB of wheels\n", $1 / 1e6}'
