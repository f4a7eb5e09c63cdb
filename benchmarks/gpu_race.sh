#!/bin/sh
# The GPU check (docs/engine.md: not yet measured on a GPU). On a CUDA machine,
# from the repository root with the venv active:
#   sh benchmarks/gpu_race.sh race    # ~5 min: 64,000 / 256,000 / 1,024,000 disks,
#                                     # float64 and float32, + float32-vs-float64 check
#   sh benchmarks/gpu_race.sh paper   # the paper-size protocol (2000 grains, a2 = 3.0)
#   sh benchmarks/gpu_race.sh fallback  # --arch cuda refused / --arch gpu on this machine
# Results go to ${OUT:-benchmarks/results}/gpu_*.
set -e
export TI_SKIP_VERSION_CHECK=ON ENABLE_TAICHI_HEADER_PRINT=0
OUT=${OUT:-benchmarks/results}
mkdir -p "$OUT"
case "${1:-race}" in
race)
    nvidia-smi --query-gpu=name,memory.total --format=csv || true
    timeout 540 python -m benchmarks.gpu_race --arch cuda --sizes 64000 256000 1024000 \
        --precision float64 float32 --steps 400 --check-steps 2000 --check-sizes 64000 \
        --json "$OUT/gpu_race.json" ;;
paper)
    for p in float64 float32; do
        timeout 560 python -m taichi_dem biaxial --arch cuda --precision $p --grains 2000 \
            --a2 3.0 --case 2 --seed 1 --no-pictures --checkpoint-every 60 \
            --out "$OUT/gpu_paper_$p" || echo "paper $p: exit $? (resume with --resume)"
    done ;;
fallback)
    python -m taichi_dem biaxial --arch gpu --grains 30 --shape disk --a2 1.0 --quiet \
        --no-pictures --strain 0.002 --full-strain 0 --out "$OUT/gpu_fallback"
    python -c "import json; print(json.load(open('$OUT/gpu_fallback/summary.json'))['arch'])" ;;
esac
